//! [`ExperimentSnapshot`]: what the readers of a results directory need of
//! its `experiment.yaml` (the experiment as `run` resolved and wrote it),
//! read once.

use serde_yaml_ng::Value;

use super::layout::Layout;
use crate::config::ConfigError;
use crate::experiment::analysis::Analysis;
use crate::experiment::load_analysis;

/// The parts of a results directory's `experiment.yaml` that reading the
/// results depends on. Reading is lenient: results written before
/// `experiment.yaml` existed, or with a file that cannot be read, get the
/// defaults (no description, no trajectories asked, nothing drawn), as a
/// report of them always did; `run` itself checks the file in full.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ExperimentSnapshot {
    /// `description:`, when it is a string.
    pub description: Option<String>,
    /// `record.trajectories:` (default false): whether the runs were asked
    /// to record their trajectories.
    pub trajectories: bool,
    /// The keys of `replicates.draw:`, in file order (none without
    /// replicates): the axes that differ between the replicates of a cell.
    pub drawn: Vec<String>,
}

impl ExperimentSnapshot {
    /// The snapshot of `layout`'s `experiment.yaml` (the defaults when
    /// there is none or it cannot be read as YAML).
    pub fn read(layout: &Layout) -> Self {
        crate::atomic::read_regular_text(&layout.experiment_file())
            .map(|text| Self::parse(&text))
            .unwrap_or_default()
    }

    /// The `analysis:` section of `layout`'s `experiment.yaml`, checked in
    /// full (an error names the file, key and line); the default analysis
    /// for results written before `experiment.yaml` existed.
    pub fn analysis(layout: &Layout) -> Result<Analysis, ConfigError> {
        let path = layout.experiment_file();
        if path.exists() {
            load_analysis(&path)
        } else {
            Ok(Analysis::default())
        }
    }

    /// The snapshot of the text of an `experiment.yaml`.
    pub fn parse(text: &str) -> Self {
        let Ok(yaml) = serde_yaml_ng::from_str::<Value>(text) else {
            return Self::default();
        };
        let description = yaml
            .get("description")
            .and_then(Value::as_str)
            .map(str::to_owned);
        let trajectories = yaml
            .get("record")
            .and_then(|r| r.get("trajectories"))
            .and_then(Value::as_bool)
            .unwrap_or(false);
        let drawn = yaml
            .get("replicates")
            .and_then(|r| r.get("draw"))
            .and_then(Value::as_mapping)
            .map(|m| {
                m.keys()
                    .filter_map(|k| k.as_str().map(str::to_owned))
                    .collect()
            })
            .unwrap_or_default();
        Self {
            description,
            trajectories,
            drawn,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fields_are_read_and_anything_else_is_left_out() {
        let s = ExperimentSnapshot::parse(
            "name: x\ndescription: two masses\nrecord: {trajectories: true, every: 5}\n\
             replicates:\n  count: 3\n  draw:\n    controller.nn.seed: seed\n    robot.mass: {uniform: [9, 11]}\n",
        );
        assert_eq!(s.description.as_deref(), Some("two masses"));
        assert!(s.trajectories);
        assert_eq!(s.drawn, ["controller.nn.seed", "robot.mass"]);
    }

    #[test]
    fn what_is_missing_or_not_yaml_gets_the_defaults() {
        assert_eq!(
            ExperimentSnapshot::parse("name: x\n"),
            ExperimentSnapshot::default()
        );
        assert_eq!(
            ExperimentSnapshot::parse(": : ["),
            ExperimentSnapshot::default()
        );
        let s = ExperimentSnapshot::parse("description: 12\nrecord: {trajectories: yes please}\n");
        assert_eq!(s, ExperimentSnapshot::default());
        let dir = tempfile::tempdir().unwrap();
        let layout = Layout::new(dir.path());
        assert_eq!(
            ExperimentSnapshot::read(&layout),
            ExperimentSnapshot::default()
        );
        std::fs::write(layout.experiment_file(), "description: here\n").unwrap();
        assert_eq!(
            ExperimentSnapshot::read(&layout).description.as_deref(),
            Some("here")
        );
    }
}
