//! Results: the printed table, `--json` and `--dump` output.

use std::io::BufWriter;
use std::path::Path;

use glam::{Quat, Vec3};
use npyz::WriterBuilder;
use serde::Serialize;

use crate::error::{EvalError, Result};

/// The outcome of one (task, variant, method) run.
#[derive(Clone, Debug, Serialize)]
pub struct TaskResult {
    pub task: String,
    pub variant: String,
    pub split: String,
    pub method: String,
    pub n_windows: usize,
    /// Windows left out (`video`: a joint behind the camera).
    #[serde(default)]
    pub skipped: usize,
    /// Metric name → value, in the protocol's order. Units are in the names'
    /// documentation (BENCHMARKS.md): millimetres for position errors.
    #[serde(serialize_with = "ordered_map")]
    pub metrics: Vec<(String, f64)>,
    /// Wall-clock seconds for the method's predictions (and metrics).
    pub seconds: f64,
    #[serde(skip)]
    pub dump: Option<Dump>,
}

/// Ground-truth and predicted global transforms of every window.
///
/// # Shapes
/// `*_positions`: `[windows * frames * joints]` metres; `*_rotations`:
/// `[windows * frames * joints]` unit quaternions (x, y, z, w). Predicted
/// rotations are NaN for methods that only predict positions.
#[derive(Clone, Debug, Default)]
pub struct Dump {
    pub windows: usize,
    pub frames: usize,
    pub joints: usize,
    pub gt_positions: Vec<Vec3>,
    pub gt_rotations: Vec<Quat>,
    pub pred_positions: Vec<Vec3>,
    pub pred_rotations: Vec<Quat>,
}

fn ordered_map<S: serde::Serializer>(v: &[(String, f64)], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(v.len()))?;
    for (k, x) in v {
        // JSON has no NaN: a metric that could not be computed is null.
        if x.is_finite() {
            m.serialize_entry(k, x)?;
        } else {
            m.serialize_entry(k, &Option::<f64>::None)?;
        }
    }
    m.end()
}

/// Prints one table per (task, variant): a row per method, a column per metric.
pub fn print_table(results: &[TaskResult]) {
    let mut groups: Vec<(&str, &str)> = Vec::new();
    for r in results {
        if !groups.contains(&(r.task.as_str(), r.variant.as_str())) {
            groups.push((&r.task, &r.variant));
        }
    }
    for (task, variant) in groups {
        let rows: Vec<&TaskResult> = results
            .iter()
            .filter(|r| r.task == task && r.variant == variant)
            .collect();
        let mut columns: Vec<&str> = Vec::new();
        for r in &rows {
            for (k, _) in &r.metrics {
                if !columns.contains(&k.as_str()) {
                    columns.push(k);
                }
            }
        }
        let skipped = if rows[0].skipped > 0 {
            format!(", {} left out: a joint behind the camera", rows[0].skipped)
        } else {
            String::new()
        };
        println!(
            "\n{task} / {variant}  ({} windows{skipped}, split {})",
            rows[0].n_windows, rows[0].split
        );
        let width = columns.iter().map(|c| c.len().max(9)).collect::<Vec<_>>();
        let name_w = rows
            .iter()
            .map(|r| r.method.len())
            .max()
            .unwrap_or(0)
            .max(12);
        print!("{:<name_w$}", "method");
        for (c, w) in columns.iter().zip(&width) {
            print!(" {:>w$}", c, w = w);
        }
        println!(" {:>9}", "seconds");
        for r in rows {
            print!("{:<name_w$}", r.method);
            for (c, w) in columns.iter().zip(&width) {
                match r.metrics.iter().find(|(k, _)| k == c) {
                    Some((_, v)) if v.is_finite() => print!(" {:>w$}", format_value(*v), w = w),
                    _ => print!(" {:>w$}", "-", w = w),
                }
            }
            println!(" {:>9.2}", r.seconds);
        }
    }
}

fn format_value(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 100.0 {
        format!("{v:.1}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
    }
}

/// Writes every result as a JSON array of
/// `{"task", "variant", "split", "method", "n_windows", "metrics", "seconds"}`.
pub fn write_json(path: &Path, results: &[TaskResult]) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| output_error(path, e))?;
    serde_json::to_writer_pretty(BufWriter::new(file), results)
        .map_err(|e| output_error(path, e))?;
    Ok(())
}

/// Writes `{task}_{variant}_{method}_{gt|pred}_{positions|rotations}.npy` into `dir`,
/// shapes `[windows, frames, joints, 3|4]`, float32.
pub fn write_dump(dir: &Path, result: &TaskResult) -> Result<()> {
    let Some(d) = &result.dump else {
        return Ok(());
    };
    std::fs::create_dir_all(dir).map_err(|e| output_error(dir, e))?;
    let stem = format!("{}_{}_{}", result.task, result.variant, result.method);
    let shape3 = [d.windows as u64, d.frames as u64, d.joints as u64, 3];
    let shape4 = [d.windows as u64, d.frames as u64, d.joints as u64, 4];
    let pos = |v: &[Vec3]| v.iter().flat_map(|p| p.to_array()).collect::<Vec<f32>>();
    let rot = |v: &[Quat]| v.iter().flat_map(|q| q.to_array()).collect::<Vec<f32>>();
    write_npy(
        &dir.join(format!("{stem}_gt_positions.npy")),
        &shape3,
        &pos(&d.gt_positions),
    )?;
    write_npy(
        &dir.join(format!("{stem}_pred_positions.npy")),
        &shape3,
        &pos(&d.pred_positions),
    )?;
    write_npy(
        &dir.join(format!("{stem}_gt_rotations.npy")),
        &shape4,
        &rot(&d.gt_rotations),
    )?;
    write_npy(
        &dir.join(format!("{stem}_pred_rotations.npy")),
        &shape4,
        &rot(&d.pred_rotations),
    )?;
    Ok(())
}

fn write_npy(path: &Path, shape: &[u64], data: &[f32]) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| output_error(path, e))?;
    let mut w = npyz::WriteOptions::new()
        .default_dtype()
        .shape(shape)
        .writer(BufWriter::new(file))
        .begin_nd()
        .map_err(|e| output_error(path, e))?;
    w.extend(data.iter().copied())
        .map_err(|e| output_error(path, e))?;
    w.finish().map_err(|e| output_error(path, e))?;
    Ok(())
}

fn output_error(path: &Path, e: impl std::fmt::Display) -> EvalError {
    EvalError::Output {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_has_the_protocol_fields_and_null_for_nan() {
        let r = TaskResult {
            task: "keys".into(),
            variant: "30".into(),
            split: "val.txt".into(),
            method: "interp".into(),
            n_windows: 3,
            skipped: 0,
            metrics: vec![("mpjpe".into(), 12.5), ("npss".into(), f64::NAN)],
            seconds: 0.5,
            dump: None,
        };
        let v: serde_json::Value = serde_json::to_value(&r).unwrap();
        assert_eq!(v["task"], "keys");
        assert_eq!(v["n_windows"], 3);
        assert_eq!(v["metrics"]["mpjpe"], 12.5);
        assert!(v["metrics"]["npss"].is_null());
        assert!(v.get("dump").is_none());
    }

    #[test]
    fn dump_writes_npy_with_shapes() {
        let dir = std::env::temp_dir().join(format!("phasemp-dump-{}", std::process::id()));
        let d = Dump {
            windows: 1,
            frames: 2,
            joints: 1,
            gt_positions: vec![Vec3::X, Vec3::Y],
            gt_rotations: vec![Quat::IDENTITY; 2],
            pred_positions: vec![Vec3::Z, Vec3::ZERO],
            pred_rotations: vec![Quat::IDENTITY; 2],
        };
        let r = TaskResult {
            task: "t".into(),
            variant: "v".into(),
            split: "s".into(),
            method: "m".into(),
            n_windows: 1,
            skipped: 0,
            metrics: vec![],
            seconds: 0.0,
            dump: Some(d),
        };
        write_dump(&dir, &r).unwrap();
        let bytes = std::fs::read(dir.join("t_v_m_gt_positions.npy")).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        assert_eq!(npy.shape(), &[1, 2, 1, 3]);
        let data: Vec<f32> = npy.into_vec().unwrap();
        assert_eq!(data, vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    }
}
