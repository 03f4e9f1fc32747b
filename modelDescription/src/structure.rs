//! `<ModelStructure>` as read from an FMU (FMI 2.0 §2.2.8): outputs, derivatives and
//! initial unknowns with their dependencies, and the checks an importer makes of them.
//! The writer computes its own (see [`crate::ModelDescription::output_indices`]).

use crate::types::{Causality, ModelDescription};

/// How an unknown depends on a known (`dependenciesKind`, FMI 2.0 §2.2.8).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
pub enum DependencyKind {
    Dependent,
    Constant,
    Fixed,
    Tunable,
    Discrete,
}

impl DependencyKind {
    /// Parses one word of `dependenciesKind`.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "dependent" => DependencyKind::Dependent,
            "constant" => DependencyKind::Constant,
            "fixed" => DependencyKind::Fixed,
            "tunable" => DependencyKind::Tunable,
            "discrete" => DependencyKind::Discrete,
            _ => return None,
        })
    }
}

/// One `<Unknown>`.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Unknown {
    /// 1-based index into `<ModelVariables>`.
    pub index: usize,
    /// The 1-based indices it depends on; `None`: the attribute is absent (it may
    /// depend on every known), `Some([])`: on none.
    pub dependencies: Option<Vec<usize>>,
    /// One kind per dependency, if given.
    pub dependencies_kind: Option<Vec<DependencyKind>>,
    /// The line of the element, for messages.
    pub line: usize,
}

/// The whole `<ModelStructure>`.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

impl ModelStructure {
    /// The output indices, in order.
    pub fn output_indices(&self) -> Vec<usize> {
        self.outputs.iter().map(|u| u.index).collect()
    }

    /// The initial-unknown indices, in order.
    pub fn initial_unknown_indices(&self) -> Vec<usize> {
        self.initial_unknowns.iter().map(|u| u.index).collect()
    }

    /// What FMI 2.0 forbids of the structure of `md`, as `(line, message)`: indices
    /// outside the variables, dependency kinds that do not pair with dependencies, and
    /// `<Outputs>` that are not exactly the variables with causality="output" (which
    /// FMPy refuses too).
    pub(crate) fn check(&self, md: &ModelDescription, end_line: usize) -> Vec<(usize, String)> {
        let n = md.variables.len();
        let mut problems = Vec::new();
        for (list, unknowns) in [
            ("Outputs", &self.outputs),
            ("Derivatives", &self.derivatives),
            ("InitialUnknowns", &self.initial_unknowns),
        ] {
            for u in unknowns {
                let in_range = |i: usize| (1..=n).contains(&i);
                if !in_range(u.index) {
                    problems.push((
                        u.line,
                        format!(
                            "<{list}><Unknown index=\"{}\">: there are {n} variables (indices 1 \
                             to {n})",
                            u.index
                        ),
                    ));
                }
                if let Some(bad) = u.dependencies.iter().flatten().find(|&&i| !in_range(i)) {
                    problems.push((
                        u.line,
                        format!(
                            "<{list}><Unknown index=\"{}\">: dependency {bad} is not a variable \
                             index (1 to {n})",
                            u.index
                        ),
                    ));
                }
                match (&u.dependencies, &u.dependencies_kind) {
                    (None, Some(_)) => problems.push((
                        u.line,
                        format!(
                            "<{list}><Unknown index=\"{}\">: dependenciesKind without \
                             dependencies",
                            u.index
                        ),
                    )),
                    (Some(d), Some(k)) if d.len() != k.len() => problems.push((
                        u.line,
                        format!(
                            "<{list}><Unknown index=\"{}\">: {} dependencies but {} \
                             dependenciesKind",
                            u.index,
                            d.len(),
                            k.len()
                        ),
                    )),
                    _ => {}
                }
            }
        }
        let listed: Vec<usize> = self.output_indices();
        for (i, v) in md.variables.iter().enumerate() {
            let index = i + 1;
            let is_output = v.causality == Causality::Output;
            if is_output && !listed.contains(&index) {
                problems.push((
                    end_line,
                    format!(
                        "the output \"{}\" (index {index}) is missing from \
                         <ModelStructure><Outputs>",
                        v.name
                    ),
                ));
            }
        }
        for u in &self.outputs {
            if let Some(v) = md.variables.get(u.index.wrapping_sub(1)) {
                if v.causality != Causality::Output {
                    problems.push((
                        u.line,
                        format!(
                            "<Outputs><Unknown index=\"{}\">: \"{}\" has causality=\"{}\", \
                             not output",
                            u.index, v.name, v.causality
                        ),
                    ));
                }
            }
        }
        problems
    }
}
