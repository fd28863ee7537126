//! coopnav: offline design of the sensor configuration and integration architecture of a
//! multi-UAV cooperative navigation system (see `docs/model.md` and MODEL.md).

pub mod eval;
pub mod model;
