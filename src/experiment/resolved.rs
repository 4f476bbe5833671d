//! The experiment as resolved: YAML that `run` accepts and that plans the
//! same runs, written beside the results as `experiment.yaml`.

use serde_yaml_ng::{Mapping, Value};

use super::key_path::{get_path, is_inside, set_path};
use super::plan::Plan;
use super::spec::{Axis, Exclusion, Variant};
use crate::config::RunConfig;

impl Plan {
    /// The experiment as resolved, as YAML that `run` accepts and that
    /// plans the same runs: name and `record` filled in, `--set` applied to
    /// the base, and the base's defaults written out (except where an axis
    /// or a variant changes `reference`, whose keys depend on its kind).
    pub fn resolved_yaml(&self) -> String {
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

    /// The experiment file for `base`: every section of the spec as
    /// written (`record` filled in), under a comment saying where it came from.
    fn experiment_yaml(&self, base: Value) -> String {
        let spec = &self.spec;
        let mut top = Mapping::new();
        top.insert("name".into(), spec.name.clone().into());
        if let Some(d) = &spec.description {
            top.insert("description".into(), d.clone().into());
        }
        top.insert("base".into(), base);
        if !spec.grid.is_empty() {
            top.insert("grid".into(), axes_yaml(&spec.grid));
        }
        let groups: Vec<Value> = spec
            .zip
            .iter()
            .enumerate()
            .filter(|(g, _)| Some(*g) != spec.replicate_group)
            .map(|(_, g)| axes_yaml(&g.axes))
            .collect();
        if !groups.is_empty() {
            top.insert("zip".into(), Value::Sequence(groups));
        }
        if !spec.variants.is_empty() {
            top.insert("variants".into(), variants_yaml(&spec.variants));
        }
        if !spec.exclude.is_empty() {
            top.insert("exclude".into(), exclusions_yaml(&spec.exclude));
        }
        let mut record = Mapping::new();
        record.insert("trajectories".into(), spec.record.trajectories.into());
        record.insert("every".into(), (spec.record.every as u64).into());
        top.insert("record".into(), Value::Mapping(record));
        if let Some(analysis) = &spec.analysis_yaml {
            top.insert("analysis".into(), analysis.clone());
        }
        if let Some(search) = &spec.search_yaml {
            top.insert("search".into(), search.clone());
        }
        if let Some(regression) = &spec.regression {
            top.insert("regression".into(), regression.clone());
        }
        if let Some(r) = &spec.replicates {
            let mut m = Mapping::new();
            m.insert("count".into(), u64::from(r.count).into());
            m.insert("seed".into(), r.seed.into());
            let mut draw = Mapping::new();
            for (path, dist) in &r.draws {
                draw.insert(
                    path.clone().into(),
                    serde_yaml_ng::to_value(dist).unwrap_or(Value::Null),
                );
            }
            m.insert("draw".into(), Value::Mapping(draw));
            top.insert("replicates".into(), Value::Mapping(m));
        }
        let body = serde_yaml_ng::to_string(&Value::Mapping(top)).unwrap_or_default();
        format!(
            "# Resolved from {} by neurointerface {} (model version {}): {} cells, {} excluded, {} distinct runs.\n\
             # Run it again with `neurointerface run` to reproduce every run; each run's full\n\
             # configuration is also in its record under runs/.\n{body}",
            spec.file,
            env!("CARGO_PKG_VERSION"),
            crate::MODEL_VERSION,
            self.cells,
            self.excluded,
            self.runs.len()
        )
    }
}

/// `{path: [values...], ...}`: a grid, or one zip group.
fn axes_yaml(axes: &[Axis]) -> Value {
    let mut m = Mapping::new();
    for axis in axes {
        m.insert(
            axis.path.clone().into(),
            Value::Sequence(axis.values.clone()),
        );
    }
    Value::Mapping(m)
}

/// `{name: {path: value, ...}, ...}`.
fn variants_yaml(variants: &[Variant]) -> Value {
    let mut vs = Mapping::new();
    for variant in variants {
        let mut o = Mapping::new();
        for ov in &variant.overrides {
            o.insert(ov.path.clone().into(), ov.value.clone());
        }
        vs.insert(variant.name.clone().into(), Value::Mapping(o));
    }
    Value::Mapping(vs)
}

/// `[{axis: value, ...}, ...]`.
fn exclusions_yaml(exclude: &[Exclusion]) -> Value {
    let list = exclude
        .iter()
        .map(|e| {
            let mut m = Mapping::new();
            for c in &e.conditions {
                m.insert(c.axis.clone().into(), c.value.clone());
            }
            Value::Mapping(m)
        })
        .collect();
    Value::Sequence(list)
}
