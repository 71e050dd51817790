//! `phasemp._native`: thin pyo3 bindings over the PhaseMP Rust crates.
//!
//! Each Python function is a line or two over the core; conversions live in
//! [`arrays`], errors in [`errors`] (the only place Rust errors become Python
//! exceptions), progress and cancellation in [`progress`]. The pure-Python
//! package `phasemp` (rust/py/python/phasemp) re-exports all of it with stubs.

mod arrays;
mod batch;
mod bvh;
mod camera;
mod classical;
mod errors;
mod fit;
mod model;
mod motion;
mod observations;
mod phase;
mod progress;
mod retarget;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_function(wrap_pyfunction!(errors::_panic_for_tests, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<motion::PySkeleton>()?;
    m.add_class::<motion::PyMotion>()?;
    m.add_class::<progress::CancelToken>()?;
    m.add_class::<model::PyModel>()?;
    m.add_function(wrap_pyfunction!(model::_model_with_network, m)?)?;
    m.add_class::<camera::PyCamera>()?;
    m.add_class::<fit::PyFit>()?;
    m.add_class::<phase::PyPhaseTrack>()?;
    m.add_function(wrap_pyfunction!(bvh::load_bvh, m)?)?;
    m.add_function(wrap_pyfunction!(bvh::parse_bvh, m)?)?;
    m.add_function(wrap_pyfunction!(bvh::save_bvh, m)?)?;
    m.add_function(wrap_pyfunction!(bvh::bvh_string, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::presets, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::detect_preset, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::preset_scores, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::preset_bone_map, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::preset_scale, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::canonical_skeleton, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::canonical_required, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::validate_bone_map, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::retarget, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::to_canonical, m)?)?;
    m.add_function(wrap_pyfunction!(classical::resample, m)?)?;
    m.add_function(wrap_pyfunction!(classical::interp, m)?)?;
    m.add_function(wrap_pyfunction!(classical::bezier, m)?)?;
    m.add_function(wrap_pyfunction!(classical::butterworth, m)?)?;
    m.add_function(wrap_pyfunction!(classical::savgol, m)?)?;
    m.add_function(wrap_pyfunction!(fit::inbetween, m)?)?;
    m.add_function(wrap_pyfunction!(fit::denoise, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit_positions, m)?)?;
    m.add_function(wrap_pyfunction!(fit::lift2d, m)?)?;
    m.add_function(wrap_pyfunction!(phase::extract_phase, m)?)?;
    m.add_function(wrap_pyfunction!(batch::find_takes, m)?)?;
    m.add_function(wrap_pyfunction!(batch::process_take, m)?)?;
    m.add_function(wrap_pyfunction!(batch::_check_take_options, m)?)?;
    m.add_function(wrap_pyfunction!(observations::load_positions, m)?)?;
    m.add_function(wrap_pyfunction!(observations::load_keypoints, m)?)?;
    Ok(())
}
