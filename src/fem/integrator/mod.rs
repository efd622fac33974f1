//! Time integration: the coupled Newmark stepper of a banded structure and the vehicles that
//! cross it ([`newmark`]), with its Woodbury coupling and the wheels' unilateral contact. It
//! knows nothing of pontoons or water.

pub mod newmark;
