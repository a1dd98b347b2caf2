//! Action and observation spaces, after the action taxonomy of the thesis (ch. 2.1).
//!
//! - discrete index: one of `n` actions (MiniGrid's 7 actions, ForbiddenRooms' 15);
//! - vectorial (multi-discrete): one index per component, e.g. a verb and an object;
//! - continuous bounded: a real vector inside a box;
//! - hybrid / parametrised: a discrete action together with the continuous parameters of that
//!   action (Masson et al. 2016), each discrete action having its own parameter box.

use rand::Rng;
use thiserror::Error;

/// Why an action does not belong to a space, or a space is ill-formed.
#[derive(Debug, Error, PartialEq)]
pub enum SpaceError {
    /// The action's kind does not match the space's kind.
    #[error("a {action} action was given to a {space} action space")]
    KindMismatch {
        /// The kind of the action that was given.
        action: &'static str,
        /// The kind of the space.
        space: &'static str,
    },
    /// A discrete index (or a component of one) is out of range.
    #[error("action index {index} is out of range: the space has {n} choices (valid: 0..{n})")]
    OutOfRange {
        /// The index given.
        index: u64,
        /// The number of choices.
        n: u64,
    },
    /// The action has the wrong number of components.
    #[error("the action has {got} components but the space has {expected}")]
    WrongLength {
        /// Components expected.
        expected: usize,
        /// Components given.
        got: usize,
    },
    /// A continuous component lies outside its bounds (or is not finite).
    #[error("component {component} = {value} is outside [{low}, {high}]")]
    OutOfBounds {
        /// Which component.
        component: usize,
        /// Its value.
        value: f32,
        /// Lower bound.
        low: f32,
        /// Upper bound.
        high: f32,
    },
    /// A space was built with invalid parameters.
    #[error("invalid space: {0}")]
    Invalid(String),
}

/// An action of any kind of the taxonomy.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// An index into a discrete space.
    Discrete(u32),
    /// One index per component of a multi-discrete space.
    MultiDiscrete(Vec<u32>),
    /// A point of a continuous box.
    Continuous(Vec<f32>),
    /// A discrete action and its continuous parameters.
    Hybrid {
        /// The discrete action.
        index: u32,
        /// Its parameters, inside that action's box.
        params: Vec<f32>,
    },
}

impl Action {
    fn kind(&self) -> &'static str {
        match self {
            Action::Discrete(_) => "discrete",
            Action::MultiDiscrete(_) => "multi-discrete",
            Action::Continuous(_) => "continuous",
            Action::Hybrid { .. } => "hybrid",
        }
    }
}

/// A bounded box of real vectors: `low[i] <= x[i] <= high[i]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    /// Lower bounds, one per component.
    pub low: Vec<f32>,
    /// Upper bounds, one per component.
    pub high: Vec<f32>,
}

impl Bounds {
    /// A box; every bound must be finite and `low <= high`.
    pub fn new(low: Vec<f32>, high: Vec<f32>) -> Result<Bounds, SpaceError> {
        if low.len() != high.len() {
            return Err(SpaceError::Invalid(format!(
                "{} lower bounds but {} upper bounds",
                low.len(),
                high.len()
            )));
        }
        for (i, (l, h)) in low.iter().zip(&high).enumerate() {
            if !l.is_finite() || !h.is_finite() || l > h {
                return Err(SpaceError::Invalid(format!(
                    "component {i}: bounds [{l}, {h}] must be finite with low <= high"
                )));
            }
        }
        Ok(Bounds { low, high })
    }

    fn contains(&self, x: &[f32]) -> Result<(), SpaceError> {
        if x.len() != self.low.len() {
            return Err(SpaceError::WrongLength {
                expected: self.low.len(),
                got: x.len(),
            });
        }
        for (i, &v) in x.iter().enumerate() {
            let (low, high) = (self.low[i], self.high[i]);
            if !(v >= low && v <= high) {
                return Err(SpaceError::OutOfBounds {
                    component: i,
                    value: v,
                    low,
                    high,
                });
            }
        }
        Ok(())
    }

    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f32> {
        self.low
            .iter()
            .zip(&self.high)
            .map(|(&l, &h)| if l == h { l } else { rng.random_range(l..=h) })
            .collect()
    }
}

/// An action space of the thesis' taxonomy.
#[derive(Clone, Debug, PartialEq)]
pub enum ActionSpace {
    /// `n` actions indexed `0..n`.
    Discrete {
        /// Number of actions.
        n: u32,
    },
    /// A vector of indices, component `i` in `0..nvec[i]`.
    MultiDiscrete {
        /// Number of choices of each component.
        nvec: Vec<u32>,
    },
    /// A real vector in a box.
    Continuous(Bounds),
    /// A discrete action `k` with parameters in `params[k]`.
    Hybrid {
        /// The parameter box of each discrete action (its length is the number of actions).
        params: Vec<Bounds>,
    },
}

impl ActionSpace {
    /// A discrete space of `n >= 1` actions.
    pub fn discrete(n: u32) -> Result<ActionSpace, SpaceError> {
        if n == 0 {
            return Err(SpaceError::Invalid(
                "a discrete space needs at least one action".into(),
            ));
        }
        Ok(ActionSpace::Discrete { n })
    }

    /// A multi-discrete space; every component needs at least one choice.
    pub fn multi_discrete(nvec: Vec<u32>) -> Result<ActionSpace, SpaceError> {
        if nvec.is_empty() || nvec.contains(&0) {
            return Err(SpaceError::Invalid(format!(
                "a multi-discrete space needs components with at least one choice each, got {nvec:?}"
            )));
        }
        Ok(ActionSpace::MultiDiscrete { nvec })
    }

    /// A short name of the space's kind.
    pub fn kind(&self) -> &'static str {
        match self {
            ActionSpace::Discrete { .. } => "discrete",
            ActionSpace::MultiDiscrete { .. } => "multi-discrete",
            ActionSpace::Continuous(_) => "continuous",
            ActionSpace::Hybrid { .. } => "hybrid",
        }
    }

    /// The number of distinct actions, or `None` for spaces with a continuous part.
    pub fn cardinality(&self) -> Option<u64> {
        match self {
            ActionSpace::Discrete { n } => Some(u64::from(*n)),
            ActionSpace::MultiDiscrete { nvec } => nvec
                .iter()
                .try_fold(1u64, |acc, &n| acc.checked_mul(u64::from(n))),
            ActionSpace::Continuous(_) => None,
            ActionSpace::Hybrid { params } => {
                if params.iter().all(|b| b.low == b.high) {
                    Some(params.len() as u64)
                } else {
                    None
                }
            }
        }
    }

    /// The dimension of the space: 1 for discrete, the number of components for multi-discrete
    /// and continuous, 1 + the largest parameter vector for hybrid.
    pub fn dim(&self) -> usize {
        match self {
            ActionSpace::Discrete { .. } => 1,
            ActionSpace::MultiDiscrete { nvec } => nvec.len(),
            ActionSpace::Continuous(b) => b.low.len(),
            ActionSpace::Hybrid { params } => {
                1 + params.iter().map(|b| b.low.len()).max().unwrap_or(0)
            }
        }
    }

    /// Checks that `action` belongs to this space, saying what is wrong if it does not.
    pub fn check(&self, action: &Action) -> Result<(), SpaceError> {
        let mismatch = || SpaceError::KindMismatch {
            action: action.kind(),
            space: self.kind(),
        };
        match (self, action) {
            (ActionSpace::Discrete { n }, Action::Discrete(i)) => check_index(*i, *n),
            (ActionSpace::MultiDiscrete { nvec }, Action::MultiDiscrete(v)) => {
                if v.len() != nvec.len() {
                    return Err(SpaceError::WrongLength {
                        expected: nvec.len(),
                        got: v.len(),
                    });
                }
                v.iter()
                    .zip(nvec)
                    .try_for_each(|(&i, &n)| check_index(i, n))
            }
            (ActionSpace::Continuous(b), Action::Continuous(x)) => b.contains(x),
            (ActionSpace::Hybrid { params }, Action::Hybrid { index, params: p }) => {
                check_index(*index, params.len() as u32)?;
                params[*index as usize].contains(p)
            }
            _ => Err(mismatch()),
        }
    }

    /// Whether `action` belongs to this space.
    pub fn contains(&self, action: &Action) -> bool {
        self.check(action).is_ok()
    }

    /// A uniformly random action of the space (uniform over the discrete part, then uniform in the
    /// parameter box).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Action {
        match self {
            ActionSpace::Discrete { n } => Action::Discrete(rng.random_range(0..*n)),
            ActionSpace::MultiDiscrete { nvec } => {
                Action::MultiDiscrete(nvec.iter().map(|&n| rng.random_range(0..n)).collect())
            }
            ActionSpace::Continuous(b) => Action::Continuous(b.sample(rng)),
            ActionSpace::Hybrid { params } => {
                let index = rng.random_range(0..params.len() as u32);
                Action::Hybrid {
                    index,
                    params: params[index as usize].sample(rng),
                }
            }
        }
    }
}

impl std::fmt::Display for ActionSpace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ActionSpace::Discrete { n } => write!(f, "Discrete({n})"),
            ActionSpace::MultiDiscrete { nvec } => write!(f, "MultiDiscrete({nvec:?})"),
            ActionSpace::Continuous(b) => write!(f, "Box({} dims)", b.low.len()),
            ActionSpace::Hybrid { params } => {
                let dims: Vec<usize> = params.iter().map(|b| b.low.len()).collect();
                write!(f, "Hybrid({} actions, params {dims:?})", params.len())
            }
        }
    }
}

fn check_index(index: u32, n: u32) -> Result<(), SpaceError> {
    if index < n {
        Ok(())
    } else {
        Err(SpaceError::OutOfRange {
            index: u64::from(index),
            n: u64::from(n),
        })
    }
}

/// The element type of an observation buffer, or of one of its parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DType {
    /// Unsigned bytes (grid encodings; the buffer of a packed space).
    U8,
    /// 32-bit token ids (text).
    U32,
    /// 32-bit floats.
    F32,
}

impl DType {
    /// The bytes of one element.
    pub fn size(self) -> usize {
        match self {
            DType::U8 => 1,
            DType::U32 | DType::F32 => 4,
        }
    }
}

impl std::fmt::Display for DType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            DType::U8 => "u8",
            DType::U32 => "u32",
            DType::F32 => "f32",
        })
    }
}

/// An element type of observation buffers: how it is written to and read from the little-endian
/// bytes of a packed observation ([`ObservationSpace::packed`], [`crate::wrappers::Packed`]).
pub trait Element: Copy + Default + Send + Sync + 'static {
    /// Its [`DType`].
    const DTYPE: DType;
    /// Writes `self` into `out` (`DTYPE.size()` bytes), little-endian.
    fn put_le(self, out: &mut [u8]);
    /// Reads one value from `bytes` (`DTYPE.size()` bytes), little-endian.
    fn get_le(bytes: &[u8]) -> Self;
}

impl Element for u8 {
    const DTYPE: DType = DType::U8;
    fn put_le(self, out: &mut [u8]) {
        out[0] = self;
    }
    fn get_le(bytes: &[u8]) -> u8 {
        bytes[0]
    }
}

impl Element for u32 {
    const DTYPE: DType = DType::U32;
    fn put_le(self, out: &mut [u8]) {
        out.copy_from_slice(&self.to_le_bytes());
    }
    fn get_le(bytes: &[u8]) -> u32 {
        u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]])
    }
}

impl Element for f32 {
    const DTYPE: DType = DType::F32;
    fn put_le(self, out: &mut [u8]) {
        out.copy_from_slice(&self.to_le_bytes());
    }
    fn get_le(bytes: &[u8]) -> f32 {
        f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]])
    }
}

/// A named part of an observation (MiniGrid's `Dict` keys: FetchAttr's `image [7, 7, 4]` then
/// its `mission [10]` tokens), with its own element type: in a space whose buffer has the
/// part's type the part is `len()` elements of the buffer from `offset` on; in a packed space
/// (a byte buffer holding parts of several types) it is `len() * dtype.size()` bytes from
/// `offset` on, each value little-endian.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObsPart {
    /// The part's name (`image`, `mission`, ...; `obs` for a space of one part).
    pub name: String,
    /// Its shape, outermost axis first.
    pub shape: Vec<usize>,
    /// The element type of its values.
    pub dtype: DType,
    /// For a categorical part, the number of values it takes (`0..categories`: a vocabulary's
    /// size for token ids); `None` for numbers and for codes of several kinds.
    pub categories: Option<usize>,
    /// Where it starts in the observation buffer, in the buffer's elements (bytes in a packed
    /// space).
    pub offset: usize,
}

impl ObsPart {
    /// Its number of values.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// Whether it has no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// How many elements of a `buffer`-typed observation buffer it spans.
    pub fn span(&self, buffer: DType) -> usize {
        if self.dtype == buffer {
            self.len()
        } else {
            self.len() * self.dtype.size() / buffer.size()
        }
    }

    /// Its values in an observation buffer of its own element type.
    pub fn of<'a, T>(&self, obs: &'a [T]) -> &'a [T] {
        &obs[self.offset..self.offset + self.len()]
    }

    /// Its bytes in a byte buffer (a packed observation, or one of u8 parts).
    pub fn bytes<'a>(&self, obs: &'a [u8]) -> &'a [u8] {
        &obs[self.offset..self.offset + self.span(DType::U8)]
    }

    /// Its `i`-th value read from a byte buffer as `T` (`T::DTYPE` must be the part's type).
    pub fn value<T: Element>(&self, obs: &[u8], i: usize) -> T {
        debug_assert_eq!(
            T::DTYPE,
            self.dtype,
            "part {} holds {}",
            self.name,
            self.dtype
        );
        let n = T::DTYPE.size();
        T::get_le(&obs[self.offset + i * n..][..n])
    }
}

/// The shape and element type of an environment's observation, and its named parts.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObservationSpace {
    /// The shape of the buffer, outermost axis first (a MiniGrid view is `[7, 7, 3]`, indexed
    /// `[x][y][channel]`; a space of several parts is flat, `[total]`).
    pub shape: Vec<usize>,
    /// The element type of the buffer (`U8` for a packed space, whatever its parts hold).
    pub dtype: DType,
    /// The named parts, in buffer order, covering it exactly (one part `obs` of `shape` for
    /// an observation of one piece).
    pub parts: Vec<ObsPart>,
}

impl ObservationSpace {
    /// A space of the given shape and element type, one part named `obs`.
    pub fn new(shape: Vec<usize>, dtype: DType) -> ObservationSpace {
        let parts = vec![ObsPart {
            name: "obs".into(),
            shape: shape.clone(),
            dtype,
            categories: None,
            offset: 0,
        }];
        ObservationSpace {
            shape,
            dtype,
            parts,
        }
    }

    /// A space of one categorical part `obs` whose values lie in `0..categories` (token ids of
    /// a vocabulary of that size).
    pub fn categorical(shape: Vec<usize>, dtype: DType, categories: usize) -> ObservationSpace {
        let mut s = ObservationSpace::new(shape, dtype);
        s.parts[0].categories = Some(categories);
        s
    }

    /// A flat space made of `parts` (name, shape), all of the buffer's element type, laid out
    /// one after the other.
    pub fn with_parts(dtype: DType, parts: &[(&str, &[usize])]) -> ObservationSpace {
        let mut offset = 0;
        let parts: Vec<ObsPart> = parts
            .iter()
            .map(|(name, shape)| {
                let p = ObsPart {
                    name: (*name).to_string(),
                    shape: shape.to_vec(),
                    dtype,
                    categories: None,
                    offset,
                };
                offset += p.len();
                p
            })
            .collect();
        ObservationSpace {
            shape: vec![offset],
            dtype,
            parts,
        }
    }

    /// This space with part `name` categorical over `0..categories` (unchanged when it has no
    /// such part).
    pub fn with_categories(mut self, name: &str, categories: usize) -> ObservationSpace {
        if let Some(p) = self.parts.iter_mut().find(|p| p.name == name) {
            p.categories = Some(categories);
        }
        self
    }

    /// The same observation as little-endian bytes: a `u8` buffer whose parts keep their own
    /// element types at byte offsets (what [`crate::wrappers::Packed`] writes). A byte space is
    /// its own packed form.
    pub fn packed(&self) -> ObservationSpace {
        let mut offset = 0;
        let parts: Vec<ObsPart> = self
            .parts
            .iter()
            .map(|p| {
                let q = ObsPart {
                    offset,
                    ..p.clone()
                };
                offset += q.span(DType::U8);
                q
            })
            .collect();
        let shape = if self.dtype == DType::U8 {
            self.shape.clone()
        } else {
            vec![offset]
        };
        ObservationSpace {
            shape,
            dtype: DType::U8,
            parts,
        }
    }

    /// The part called `name`.
    pub fn part(&self, name: &str) -> Option<&ObsPart> {
        self.parts.iter().find(|p| p.name == name)
    }

    /// The number of elements of one observation buffer.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// Whether an observation has no element.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl std::fmt::Display for ObservationSpace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let typed = |p: &ObsPart| {
            if p.dtype == self.dtype {
                format!("{:?}", p.shape)
            } else {
                format!("{}{:?}", p.dtype, p.shape)
            }
        };
        if self.parts.len() == 1 && self.parts[0].dtype == self.dtype {
            return write!(f, "{}{:?}", self.dtype, self.shape);
        }
        write!(f, "{}{{", self.dtype)?;
        for (i, p) in self.parts.iter().enumerate() {
            let sep = if i == 0 { "" } else { ", " };
            write!(f, "{sep}{}: {}", p.name, typed(p))?;
        }
        f.write_str("}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn parts_lie_one_after_the_other_and_cover_the_buffer() {
        let s =
            ObservationSpace::with_parts(DType::U8, &[("image", &[7, 7, 4]), ("mission", &[10])]);
        assert_eq!(s.len(), 206);
        let mission = s.part("mission").unwrap();
        assert_eq!((mission.offset, mission.len()), (196, 10));
        let buf: Vec<u8> = (0..206).map(|i| i as u8).collect();
        assert_eq!(mission.of(&buf)[0], 196);
        assert!(s.part("text").is_none());
        assert_eq!(s.to_string(), "u8{image: [7, 7, 4], mission: [10]}");
        let one = ObservationSpace::new(vec![7, 7, 3], DType::U8);
        assert_eq!(one.parts.len(), 1);
        assert_eq!(one.parts[0].shape, vec![7, 7, 3]);
        assert_eq!(one.to_string(), "u8[7, 7, 3]");
    }

    #[test]
    fn a_packed_space_keeps_each_parts_type_at_byte_offsets() {
        let s = ObservationSpace::with_parts(DType::U32, &[("text", &[3, 5]), ("turn", &[1])])
            .with_categories("text", 300);
        let p = s.packed();
        assert_eq!((p.dtype, p.len()), (DType::U8, 64));
        let text = p.part("text").unwrap();
        let turn = p.part("turn").unwrap();
        assert_eq!((text.offset, text.span(DType::U8)), (0, 60));
        assert_eq!((turn.offset, turn.dtype), (60, DType::U32));
        assert_eq!(text.categories, Some(300));
        assert_eq!(p.to_string(), "u8{text: u32[3, 5], turn: u32[1]}");
        let mut buf = vec![0u8; 64];
        299u32.put_le(&mut buf[4..8]);
        7u32.put_le(&mut buf[60..64]);
        assert_eq!(text.value::<u32>(&buf, 1), 299);
        assert_eq!(turn.value::<u32>(&buf, 0), 7);
        assert_eq!(turn.bytes(&buf), &[7, 0, 0, 0]);
        // A byte space is its own packed form.
        let grid = ObservationSpace::new(vec![7, 7, 3], DType::U8);
        assert_eq!(grid.packed(), grid);
        let one = ObservationSpace::categorical(vec![4], DType::F32, 2).packed();
        assert_eq!(
            (one.shape.clone(), one.parts[0].dtype),
            (vec![16], DType::F32)
        );
        assert_eq!(f32::get_le(&1.5f32.to_le_bytes()), 1.5);
    }

    #[test]
    fn samples_belong_to_their_space() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let spaces = [
            ActionSpace::discrete(7).unwrap(),
            ActionSpace::multi_discrete(vec![5, 9]).unwrap(),
            ActionSpace::Continuous(Bounds::new(vec![-1.0, 0.0], vec![1.0, 2.0]).unwrap()),
            ActionSpace::Hybrid {
                params: vec![
                    Bounds::new(vec![0.0], vec![1.0]).unwrap(),
                    Bounds::new(vec![], vec![]).unwrap(),
                    Bounds::new(vec![-3.0, -3.0], vec![3.0, 3.0]).unwrap(),
                ],
            },
        ];
        for space in &spaces {
            for _ in 0..200 {
                let a = space.sample(&mut rng);
                assert_eq!(space.check(&a), Ok(()), "{space}: {a:?}");
            }
        }
    }

    #[test]
    fn sizes_follow_the_taxonomy() {
        assert_eq!(ActionSpace::discrete(15).unwrap().cardinality(), Some(15));
        let verb_object = ActionSpace::multi_discrete(vec![5, 9]).unwrap();
        assert_eq!(verb_object.cardinality(), Some(45));
        assert_eq!(verb_object.dim(), 2);
        let cont = ActionSpace::Continuous(Bounds::new(vec![0.0; 3], vec![1.0; 3]).unwrap());
        assert_eq!(cont.cardinality(), None);
        assert_eq!(cont.dim(), 3);
    }

    #[test]
    fn bad_actions_are_explained() {
        let s = ActionSpace::discrete(7).unwrap();
        assert_eq!(
            s.check(&Action::Discrete(7)),
            Err(SpaceError::OutOfRange { index: 7, n: 7 })
        );
        let msg = s
            .check(&Action::Continuous(vec![0.0]))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("continuous action was given to a discrete"),
            "{msg}"
        );
        let b = ActionSpace::Continuous(Bounds::new(vec![0.0], vec![1.0]).unwrap());
        assert!(matches!(
            b.check(&Action::Continuous(vec![f32::NAN])),
            Err(SpaceError::OutOfBounds { .. })
        ));
        assert!(ActionSpace::discrete(0).is_err());
        assert!(ActionSpace::multi_discrete(vec![3, 0]).is_err());
        assert!(Bounds::new(vec![1.0], vec![0.0]).is_err());
    }
}
