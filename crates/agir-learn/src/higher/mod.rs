//! HIGhER (thesis ch. 4; Cideron et al. 2020): goal-conditioned DQN with hindsight relabelling
//! of language goals. What is here so far: the goal-conditioned Q-network ([`network`]), the
//! instruction generator ([`generator`]), the relabelling variants as pure decisions
//! ([`relabel`]) and the generator's language metrics ([`language`]). The agent's training
//! loop and the generator's schedule come next (see the HIGhER issue); the environment is
//! `agir_grid::envs::FetchAttr`.

pub mod generator;
pub mod language;
pub mod network;
pub mod relabel;
