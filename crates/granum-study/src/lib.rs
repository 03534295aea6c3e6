//! granum-study: the split-bottom shear cell, its analysis and the campaigns.

pub mod analysis;
pub mod campaign;
pub mod cell;
pub mod cgrun;
pub mod checkpoint;
pub mod fields_out;
pub mod fit;
pub mod point;
pub mod reference;
pub mod rng;
pub mod run;
pub mod samples;
pub mod scheduler;
