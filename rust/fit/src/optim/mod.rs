//! The optimisers the stages share, on flat `f32` parameter vectors:
//! [`adam`] (stage 1, collocation, shooting's default) and [`lbfgs`] (L-BFGS
//! with a strong-Wolfe line search, HuMoR's stage 3, for shooting).

pub mod adam;
pub mod lbfgs;
