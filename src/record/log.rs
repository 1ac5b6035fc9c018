//! One row of a simulation's energy log (`energy.csv`, the energy plot): the iteration, its
//! weighted energy terms and its Procrustes distance. The simulator fills the log; writers and
//! the plot read it.

use serde::{Deserialize, Serialize};

use crate::record::terms::Terms;

/// One row of the energy log (`energy.csv`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogRow {
    /// The iteration.
    pub iteration: usize,
    /// The weighted energy terms.
    pub terms: Terms,
    /// The Procrustes distance to the target.
    pub procrustes: f64,
}
