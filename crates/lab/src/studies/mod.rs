//! The kinds of study the runner can execute, one module each, and [`build`] which picks the
//! module for an experiment's `kind`.
//!
//! A study turns an [`ExperimentConfig`] into a [`Study`]: it builds domains, agents and
//! teachers, checks everything up front (so bad input fails before anything is written), and
//! runs one seed of one arm on request.

pub mod apprenticeship;
pub mod demonstration;
pub mod instruction;
pub mod lock;

use crate::config::{ExperimentConfig, StudyKind};
use crate::runner::Study;

/// Builds the study an experiment needs, checking every part of its configuration.
pub fn build(config: &ExperimentConfig) -> anyhow::Result<Box<dyn Study>> {
    match config.kind {
        StudyKind::Apprenticeship => Ok(Box::new(apprenticeship::ApprenticeshipStudy::new(config)?)),
        StudyKind::Instruction => Ok(Box::new(instruction::InstructionStudy::new(config)?)),
        StudyKind::Lock => Ok(Box::new(lock::LockStudy::new(config)?)),
        StudyKind::Demonstration => Ok(Box::new(demonstration::DemonstrationStudy::new(config)?)),
    }
}
