//! `ModelStructure`, derived from the variables so that it can never disagree with them.

use crate::{Causality, DependencyKind, DescriptionError, Initial, ModelDescription};

/// One `Unknown` of `ModelStructure`: a variable by 1-based index, and its knowns.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unknown {
    /// 1-based index into `ModelVariables`.
    pub index: usize,
    /// The knowns it depends on, by 1-based index in ascending order; `None` means all.
    pub dependencies: Option<Vec<(usize, DependencyKind)>>,
}

/// The `ModelStructure` element as written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelStructure {
    /// Every output, in `ModelVariables` order.
    pub outputs: Vec<Unknown>,
    /// Every state derivative (Model Exchange), in `ModelVariables` order: the
    /// order of the continuous states `x` of `fmi2GetContinuousStates`.
    pub derivatives: Vec<Unknown>,
    /// Every unknown of Initialization Mode, sorted by index.
    pub initial_unknowns: Vec<Unknown>,
}

impl ModelDescription {
    /// The 1-based `ModelVariables` index of the variable called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables
            .iter()
            .position(|v| v.name == name)
            .map(|i| i + 1)
    }

    /// 1-based indices of the `causality="output"` variables, in `ModelVariables` order.
    pub fn output_indices(&self) -> Vec<usize> {
        self.indices_where(|v| v.causality == Causality::Output)
    }

    /// 1-based indices of the state derivatives (variables with `derivative`), ascending.
    pub fn derivative_indices(&self) -> Vec<usize> {
        self.indices_where(|v| v.derivative_of.is_some())
    }

    /// The continuous states, by 1-based index, in the order of their derivatives.
    pub fn state_indices(&self) -> Vec<usize> {
        self.variables
            .iter()
            .filter_map(|v| v.derivative_of.as_deref())
            .filter_map(|state| self.index_of(state))
            .collect()
    }

    /// 1-based indices of the initial unknowns, ascending: outputs whose effective
    /// initial is approx or calculated, every calculated parameter, and (Model
    /// Exchange) the states and state derivatives whose initial is approx or calculated.
    pub fn initial_unknown_indices(&self) -> Vec<usize> {
        let states = self.state_indices();
        let not_exact = |v: &crate::ScalarVariable| {
            matches!(
                v.effective_initial(),
                Some(Initial::Approx | Initial::Calculated)
            )
        };
        (1..)
            .zip(&self.variables)
            .filter(|(i, v)| match v.causality {
                Causality::Output => not_exact(v),
                Causality::CalculatedParameter => true,
                _ => (v.derivative_of.is_some() || states.contains(i)) && not_exact(v),
            })
            .map(|(i, _)| i)
            .collect()
    }

    fn indices_where(&self, keep: impl Fn(&crate::ScalarVariable) -> bool) -> Vec<usize> {
        (1..)
            .zip(&self.variables)
            .filter(|(_, v)| keep(v))
            .map(|(i, _)| i)
            .collect()
    }

    /// The `ModelStructure` to write, with dependencies resolved to indices.
    pub fn model_structure(&self) -> Result<ModelStructure, DescriptionError> {
        self.validate()?;
        self.structure_of_valid()
    }

    /// [`Self::model_structure`] for a description already validated.
    pub(crate) fn structure_of_valid(&self) -> Result<ModelStructure, DescriptionError> {
        let outputs = self
            .output_indices()
            .into_iter()
            .map(|index| self.unknown(index))
            .collect::<Result<_, _>>()?;
        let derivatives = self
            .derivative_indices()
            .into_iter()
            .map(|index| self.unknown(index))
            .collect::<Result<_, _>>()?;
        let initial_unknowns = self
            .initial_unknown_indices()
            .into_iter()
            .map(|index| {
                // A variable's one `dependencies` list describes the unknown where it is
                // listed first: an output's list is about communication points, which
                // says nothing about Initialization Mode. Omitting the attribute there
                // ("depends on all knowns") is always true; a guess could be false.
                // The same holds for a derivative's list, which is about continuous time.
                let v = &self.variables[index - 1];
                if v.causality == Causality::Output || v.derivative_of.is_some() {
                    Ok(Unknown {
                        index,
                        dependencies: None,
                    })
                } else {
                    self.unknown(index)
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(ModelStructure {
            outputs,
            derivatives,
            initial_unknowns,
        })
    }

    fn unknown(&self, index: usize) -> Result<Unknown, DescriptionError> {
        let variable = &self.variables[index - 1];
        let dependencies = match &variable.dependencies {
            None => None,
            Some(list) => {
                let mut resolved = list
                    .iter()
                    .map(|(name, kind)| {
                        self.index_of(name).map(|i| (i, *kind)).ok_or_else(|| {
                            DescriptionError(format!(
                                "variable \"{}\" depends on \"{name}\", which is not a variable of this model",
                                variable.name
                            ))
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                // The schema wants the indices in ascending order.
                resolved.sort_by_key(|&(i, _)| i);
                Some(resolved)
            }
        };
        Ok(Unknown {
            index,
            dependencies,
        })
    }

    /// This description with every implied attribute made explicit, as `to_xml` writes
    /// it: `initial` set to its effective value and dependencies in index order.
    /// `parse_xml(&d.to_xml()?)` returns `d.canonical()`, and both have the same GUID.
    pub fn canonical(&self) -> ModelDescription {
        let mut canonical = self.clone();
        for v in &mut canonical.variables {
            v.initial = v.effective_initial();
            if let Some(list) = &mut v.dependencies {
                list.sort_by_key(|(name, _)| self.index_of(name));
            }
        }
        canonical
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::example;
    use crate::{RealRef, ScalarVariable, Variability};

    #[test]
    fn outputs_are_every_output_in_order() {
        let md = example();
        assert_eq!(md.output_indices(), [4, 6, 9, 10]);
        let names: Vec<_> = md
            .output_indices()
            .iter()
            .map(|&i| md.variables[i - 1].name.as_str())
            .collect();
        assert_eq!(names, ["phi", "delta", "steps", "saturated"]);
    }

    #[test]
    fn initial_unknowns_are_calculated_or_approx_outputs_and_calculated_parameters() {
        let md = example();
        // delta (6) is an exact output: known at initialization, so not listed.
        assert_eq!(md.initial_unknown_indices(), [4, 8, 9, 10]);
    }

    #[test]
    fn initial_unknowns_stay_sorted_wherever_calculated_parameters_sit() {
        let mut md = example();
        md.variables.insert(
            0,
            ScalarVariable::real("first", RealRef::new(90))
                .causality(Causality::CalculatedParameter)
                .variability(Variability::Tunable),
        );
        md.variables.push(
            ScalarVariable::real("last", RealRef::new(91))
                .causality(Causality::CalculatedParameter)
                .variability(Variability::Fixed)
                .initial(Initial::Approx)
                .start_real(1.0),
        );
        let indices = md.initial_unknown_indices();
        assert_eq!(indices, [1, 5, 9, 10, 11, 13]);
        assert!(indices.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn structure_resolves_names_to_sorted_indices() {
        let mut md = example();
        md.variables[8] = md.variables[8].clone().depends_on(&[
            ("T_delta", DependencyKind::Dependent),
            ("v", DependencyKind::Dependent),
        ]);
        let structure = match md.model_structure() {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(
            structure.outputs,
            [
                Unknown {
                    index: 4,
                    dependencies: Some(vec![])
                },
                Unknown {
                    index: 6,
                    dependencies: Some(vec![(7, DependencyKind::Constant)])
                },
                Unknown {
                    index: 9,
                    dependencies: Some(vec![
                        (2, DependencyKind::Dependent),
                        (3, DependencyKind::Dependent)
                    ])
                },
                Unknown {
                    index: 10,
                    dependencies: None
                },
            ]
        );
        let initial: Vec<_> = structure
            .initial_unknowns
            .iter()
            .map(|u| (u.index, u.dependencies.clone()))
            .collect();
        assert_eq!(
            initial,
            [
                (4, None),
                (8, Some(vec![(5, DependencyKind::Dependent)])),
                (9, None),
                (10, None)
            ]
        );
    }

    #[test]
    fn structure_of_an_invalid_description_is_an_error() {
        let mut md = example();
        md.variables[3] = md.variables[3]
            .clone()
            .depends_on(&[("missing", DependencyKind::Dependent)]);
        assert!(md.model_structure().is_err());
    }

    #[test]
    fn canonical_makes_initial_explicit_and_sorts_dependencies() {
        let mut md = example();
        md.variables[8] = md.variables[8].clone().depends_on(&[
            ("T_delta", DependencyKind::Dependent),
            ("v", DependencyKind::Dependent),
        ]);
        let c = md.canonical();
        assert_eq!(c.variables[3].initial, Some(Initial::Calculated));
        assert_eq!(c.variables[1].initial, None); // an input never has one
        let names: Vec<_> = c.variables[8]
            .dependencies
            .iter()
            .flatten()
            .map(|(n, _)| n.as_str())
            .collect();
        assert_eq!(names, ["v", "T_delta"]);
    }
}
