//! One module per subcommand.

pub mod compare;
pub mod conditions;
pub mod cycles;
pub mod dcp;
pub mod drive;
pub mod fit_curve;
pub mod fmu;
pub mod hydraulics;
pub mod layouts;
pub mod maps;
pub mod rt;
pub mod run;
pub mod sil;
pub mod sweep;
