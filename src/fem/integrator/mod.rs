//! Time integration: the coupled Newmark stepper of a banded structure and the vehicles that
//! cross it. `newmark` is the step (and a change of mass between steps); `coupling` the bodies
//! eliminated exactly and the Woodbury solve of the moving contacts; `wheels` the wheels'
//! unilateral contact and its active set; `constants` the step's Newmark constants. It knows
//! nothing of pontoons or water.

pub mod constants;
pub mod coupling;
pub mod newmark;
pub mod wheels;
