//! Support for the crate's unit tests, in one place: scratch folders, camera fixtures,
//! synthetic point sets, hand-built pixel indices and (with SAM) the generated test
//! models. Random data comes from the crate's one generator,
//! [`crate::util::rng::SplitMix64`].

pub mod cameras;
pub mod clouds;
pub mod pixel_index;
#[cfg(feature = "sam")]
pub mod sam_models;
pub mod scratch;
