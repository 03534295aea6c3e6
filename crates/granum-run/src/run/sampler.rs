//! The hook through which something watches the shear stage.

use granum_io::container::{DecodeError, Decoder, Encoder};

use super::error::RunError;
use crate::cell::CellRun;

/// Something that watches the shear stage: called at every sample step, and
/// saved with the checkpoint so a resumed run continues it exactly.
pub trait ShearSampler {
    /// Steps between samples (within the shear stage).
    fn every_steps(&self) -> u64;
    /// Takes one sample.
    fn sample(&mut self, run: &CellRun) -> Result<(), RunError>;
    /// Appends the sampler's state to a checkpoint payload.
    fn save(&self, e: &mut Encoder);
    /// Restores the state written by `save`.
    fn load(&mut self, d: &mut Decoder) -> Result<(), DecodeError>;
}

/// A sampler that does nothing.
pub struct NoSampler;

impl ShearSampler for NoSampler {
    fn every_steps(&self) -> u64 {
        u64::MAX
    }
    fn sample(&mut self, _: &CellRun) -> Result<(), RunError> {
        Ok(())
    }
    fn save(&self, _: &mut Encoder) {}
    fn load(&mut self, _: &mut Decoder) -> Result<(), DecodeError> {
        Ok(())
    }
}
