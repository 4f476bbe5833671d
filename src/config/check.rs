//! Validation of configuration values: each problem is collected with its key
//! path, so that a file with several mistakes reports them all at once.

use std::fmt;

/// One problem with a configuration value.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigIssue {
    /// Key path in the crate-wide syntax `controller.pd.kp[0]`.
    pub path: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for ConfigIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

/// Collects [`ConfigIssue`]s; the `require_*` helpers check one value each.
#[derive(Debug, Default)]
pub(crate) struct Checker {
    issues: Vec<ConfigIssue>,
}

impl Checker {
    /// An empty checker.
    pub(crate) fn new() -> Self {
        Self::default()
    }

    /// Record a problem at `path`.
    pub(crate) fn fail(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.issues.push(ConfigIssue {
            path: path.into(),
            message: message.into(),
        });
    }

    /// The value must be a finite number. `path` is written out only for a
    /// value that fails (planning checks every cell's configuration, so a
    /// list element's path is passed as `format_args!`, unformatted).
    pub(crate) fn require_finite<P: fmt::Display + Copy>(&mut self, path: P, value: f64) -> bool {
        if value.is_finite() {
            true
        } else {
            self.fail(
                path.to_string(),
                format!("must be a finite number (got {value})"),
            );
            false
        }
    }

    /// The value must be finite and > 0.
    pub(crate) fn require_positive<P: fmt::Display + Copy>(&mut self, path: P, value: f64) {
        if self.require_finite(path, value) && value <= 0.0 {
            self.fail(path.to_string(), format!("must be > 0 (got {value})"));
        }
    }

    /// The value must be finite and ≥ 0.
    pub(crate) fn require_non_negative<P: fmt::Display + Copy>(&mut self, path: P, value: f64) {
        if self.require_finite(path, value) && value < 0.0 {
            self.fail(path.to_string(), format!("must be >= 0 (got {value})"));
        }
    }

    /// Every element must be finite and ≥ 0.
    pub(crate) fn require_all_non_negative(&mut self, path: &str, values: &[f64]) {
        for (i, v) in values.iter().enumerate() {
            self.require_non_negative(format_args!("{path}[{i}]"), *v);
        }
    }

    /// Every element must be finite.
    pub(crate) fn require_all_finite(&mut self, path: &str, values: &[f64]) {
        for (i, v) in values.iter().enumerate() {
            self.require_finite(format_args!("{path}[{i}]"), *v);
        }
    }

    /// Every element must be finite and > 0.
    pub(crate) fn require_all_positive(&mut self, path: &str, values: &[f64]) {
        for (i, v) in values.iter().enumerate() {
            self.require_positive(format_args!("{path}[{i}]"), *v);
        }
    }

    /// The problems found so far.
    pub(crate) fn issues(&self) -> &[ConfigIssue] {
        &self.issues
    }

    /// All problems found, in the order they were found.
    pub(crate) fn into_issues(self) -> Vec<ConfigIssue> {
        self.issues
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_report_path_and_value() {
        let mut c = Checker::new();
        c.require_positive("a", 0.0);
        c.require_positive("b", f64::NAN);
        c.require_non_negative("c", -1.0);
        c.require_non_negative("d", 0.0);
        c.require_all_positive("e", &[1.0, -2.0]);
        let issues = c.into_issues();
        let paths: Vec<_> = issues.iter().map(|i| i.path.as_str()).collect();
        assert_eq!(paths, ["a", "b", "c", "e[1]"]);
        assert_eq!(issues[0].message, "must be > 0 (got 0)");
        assert!(issues[1].message.contains("finite"));
    }

    #[test]
    fn list_checks_name_each_failing_element_as_the_single_checks_do() {
        let values = [0.0, -0.0, 1.0, -1.0, f64::NAN, f64::INFINITY];
        let issues = |f: &dyn Fn(&mut Checker)| {
            let mut c = Checker::new();
            f(&mut c);
            c.into_issues()
        };
        let single = |g: fn(&mut Checker, &str, f64)| {
            issues(&|c| {
                for (i, v) in values.iter().enumerate() {
                    g(c, &format!("k[{i}]"), *v);
                }
            })
        };
        assert_eq!(
            issues(&|c| c.require_all_finite("k", &values)),
            single(|c, p, v| {
                c.require_finite(p, v);
            })
        );
        assert_eq!(
            issues(&|c| c.require_all_non_negative("k", &values)),
            single(|c, p, v| c.require_non_negative(p, v))
        );
        assert_eq!(
            issues(&|c| c.require_all_positive("k", &values)),
            single(|c, p, v| c.require_positive(p, v))
        );
        let paths: Vec<String> = issues(&|c| c.require_all_positive("k", &values))
            .into_iter()
            .map(|i| i.path)
            .collect();
        assert_eq!(paths, ["k[0]", "k[1]", "k[3]", "k[4]", "k[5]"]);
    }
}
