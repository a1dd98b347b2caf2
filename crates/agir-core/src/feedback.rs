//! The feedback an environment gives about the action it was asked to take.

/// What the environment says about the action of a step (thesis ch. 2.3 and 3.3).
///
/// - `rejected`: the environment refused the action (MDP-F's feedback signal, F(s, a) = 1). A
///   rejected action leaves the state unchanged.
/// - `effective`: the step changed the full underlying state (s_{t+1} != s_t), computed on the
///   state itself, not on the observation: turning in an empty room is effective even when the
///   view looks the same.
///
/// A rejected action is never effective. Agents may use or ignore either signal: plain DQN never
/// reads `rejected`, DoWhaM reads only `effective`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Feedback {
    /// The environment refused the action; the state is unchanged.
    pub rejected: bool,
    /// The step changed the underlying state.
    pub effective: bool,
}

impl Feedback {
    /// The feedback of a refused action: rejected, not effective.
    pub const REJECTED: Feedback = Feedback {
        rejected: true,
        effective: false,
    };

    /// The feedback of an accepted action that did or did not change the state.
    pub const fn accepted(effective: bool) -> Feedback {
        Feedback {
            rejected: false,
            effective,
        }
    }
}
