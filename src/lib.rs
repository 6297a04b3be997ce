//! seaice: the elastic-decohesive model of pack ice (Schreyer et al. 2006) at a material point and
//! inside a 2D material-point method (Sulsky et al. 2005/2007), with the Schulkes et al. (1998)
//! rectangle test as run by the seed paper. All quantities SI: stress in Pa (Cauchy stress of the ice
//! cross-section), lengths in m, times in s.

pub mod calibrate;
pub mod driver;
pub mod elementary;
pub mod envelope;
pub mod error;
pub mod field;
pub mod hard_cases;
pub mod io;
pub mod lkf;
pub mod material;
pub mod mpm;
pub mod output;
pub mod plausible;
pub mod plot;
pub mod reference;
pub mod scene;
pub mod scene_files;
pub mod tensor;
pub mod validate;

pub use error::SpecError;
pub use material::{Material, PointState};
pub use tensor::Sym2;
