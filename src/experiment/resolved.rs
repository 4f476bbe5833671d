//! The experiment as resolved: YAML that `run` accepts and that plans the
//! same runs, written beside the results as `experiment.yaml`.

use serde_yaml_ng::{Mapping, Value};

use super::key_path::{get_path, is_inside, set_path};
use super::plan::Plan;
use crate::config::RunConfig;

impl Plan {
    /// The experiment as resolved, as YAML that `run` accepts and that
    /// plans the same runs: name and `record` filled in, `--set` applied to
    /// the base, and the base's defaults written out (except where an axis
    /// or a variant changes `reference`, whose keys depend on its kind).
    pub(crate) fn resolved_yaml(&self) -> String {
        let spec = &self.spec;
        let mut base = spec.base.clone();
        for set in &spec.sets {
            set_path(&mut base, &set.path, &set.value);
        }
        let written_base = base.clone();
        if let Ok(filled) = serde_yaml_ng::from_value::<RunConfig>(base.clone())
            && let Ok(mut filled) = serde_yaml_ng::to_value(&filled)
        {
            let touches_reference = spec
                .axes()
                .map(|a| a.path.as_str())
                .chain(
                    spec.variants
                        .iter()
                        .flat_map(|v| v.overrides.iter().map(|o| o.path.as_str())),
                )
                .any(|p| p == "reference" || is_inside(p, "reference"));
            if touches_reference && let Value::Mapping(m) = &mut filled {
                match get_path(&written_base, "reference") {
                    Some(r) => {
                        m.insert("reference".into(), r.clone());
                    }
                    None => {
                        m.remove("reference");
                    }
                }
            }
            base = filled;
        }
        // Filling in the defaults is safe for every section but the tagged
        // `reference` (kept as written above when an axis or a variant
        // changes it); tests check that the result plans the same runs.
        self.experiment_yaml(base)
    }

    fn experiment_yaml(&self, base: Value) -> String {
        let spec = &self.spec;
        let mut top = Mapping::new();
        top.insert("name".into(), spec.name.clone().into());
        if let Some(d) = &spec.description {
            top.insert("description".into(), d.clone().into());
        }
        top.insert("base".into(), base);
        if !spec.grid.is_empty() {
            let mut g = Mapping::new();
            for axis in &spec.grid {
                g.insert(
                    axis.path.clone().into(),
                    Value::Sequence(axis.values.clone()),
                );
            }
            top.insert("grid".into(), Value::Mapping(g));
        }
        if !spec.zip.is_empty() {
            let groups = spec
                .zip
                .iter()
                .map(|group| {
                    let mut g = Mapping::new();
                    for axis in &group.axes {
                        g.insert(
                            axis.path.clone().into(),
                            Value::Sequence(axis.values.clone()),
                        );
                    }
                    Value::Mapping(g)
                })
                .collect();
            top.insert("zip".into(), Value::Sequence(groups));
        }
        if !spec.variants.is_empty() {
            let mut vs = Mapping::new();
            for variant in &spec.variants {
                let mut o = Mapping::new();
                for ov in &variant.overrides {
                    o.insert(ov.path.clone().into(), ov.value.clone());
                }
                vs.insert(variant.name.clone().into(), Value::Mapping(o));
            }
            top.insert("variants".into(), Value::Mapping(vs));
        }
        if !spec.exclude.is_empty() {
            let list = spec
                .exclude
                .iter()
                .map(|e| {
                    let mut m = Mapping::new();
                    for c in &e.conditions {
                        m.insert(c.axis.clone().into(), c.value.clone());
                    }
                    Value::Mapping(m)
                })
                .collect();
            top.insert("exclude".into(), Value::Sequence(list));
        }
        let mut record = Mapping::new();
        record.insert("trajectories".into(), spec.record.trajectories.into());
        record.insert("every".into(), (spec.record.every as u64).into());
        top.insert("record".into(), Value::Mapping(record));
        let body = serde_yaml_ng::to_string(&Value::Mapping(top)).unwrap_or_default();
        format!(
            "# Resolved from {} by neurointerface {} (model version {}): {} cells, {} excluded, {} distinct runs.\n\
             # Run it again with `neurointerface run` to reproduce every run; each run's full\n\
             # configuration is also in runs/<run_id>.json.\n{body}",
            spec.file,
            env!("CARGO_PKG_VERSION"),
            crate::MODEL_VERSION,
            self.cells,
            self.excluded,
            self.runs.len()
        )
    }
}
