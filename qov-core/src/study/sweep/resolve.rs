//! What each varied name sets in a run: a model parameter, or a controller gain.

use super::*;

/// What each range sets, checked against the controller at the first corner (which tells the gains
/// its law uses) and against the names the caller fixed.
pub(super) fn resolve_all<R: Registry>(
    plant: &Plant<R>,
    controller: &ControllerSpec,
    ranges: &[Range],
    fixed: &[String],
) -> Result<Vec<Varied>> {
    let flags = flag_gains(controller);
    let mut start_gains = [None; 3];
    for r in ranges {
        if let Some(g) = CONTROLLER_NAMES.iter().position(|n| *n == r.name)
            && flags[g].is_none()
        {
            start_gains[g] = Some(r.start);
        }
    }
    let (law, _) =
        spec(controller, plant.controller_defaults(), start_gains).law(plant.parameters())?;
    let mut varied = Vec::with_capacity(ranges.len());
    for r in ranges {
        let v = resolve(plant.model(), controller, &r.name, &law)?;
        if fixed.contains(&r.name) {
            return Err(SweepStudyError::FixedAndVaried {
                name: r.name.clone(),
            }
            .into());
        }
        varied.push(v);
    }
    Ok(varied)
}

/// Which setting a varied name sets, or why it cannot be varied.
pub(super) fn resolve(
    model: &crate::Model,
    controller: &ControllerSpec,
    name: &str,
    law: &Law,
) -> Result<Varied> {
    let parameter = model.parameter_index(name);
    let Some(g) = CONTROLLER_NAMES.iter().position(|n| *n == name) else {
        return match parameter {
            Some(i) => Ok(Varied {
                parameter: Some(i),
                controller: None,
            }),
            None if model.derived.iter().any(|d| d.name == name) => {
                // The refusal `set` gives: a derived parameter follows the ones it is computed from.
                let mut probe = crate::model::ParameterSet::defaults(model);
                Err(probe.set(model, name, 0.0).unwrap_err().into())
            }
            None => {
                let names = || model.parameters.iter().map(|p| p.name.as_str());
                Err(SweepStudyError::UnknownVaried {
                    name: name.to_string(),
                    model: model.name.clone(),
                    parameters: names().map(str::to_string).collect(),
                    hint: crate::study::suggest(name, names().chain(CONTROLLER_NAMES)),
                }
                .into())
            }
        };
    };
    if let Some(value) = flag_gains(controller)[g] {
        return Err(SweepStudyError::GainTwice {
            name: name.to_string(),
            value,
        }
        .into());
    }
    let used = match law {
        Law::Passive => false,
        Law::Skyhook { .. } => g == 0,
        Law::Groundhook { .. } => g == 1,
        Law::Hybrid { .. } => true,
    };
    let effective_parameter = parameter.filter(|&i| model.parameters[i].role != Role::Unused);
    if !used && effective_parameter.is_none() {
        return Err(SweepStudyError::GainUnused {
            name: name.to_string(),
            law: law.name(),
            wants: ["skyhook or hybrid", "groundhook or hybrid", "hybrid"][g],
        }
        .into());
    }
    Ok(Varied {
        parameter,
        controller: used.then_some(g),
    })
}

/// The gains (csky, cgnd, alpha) a controller spec sets.
pub(super) fn flag_gains(controller: &ControllerSpec) -> [Option<f64>; 3] {
    [controller.csky, controller.cgnd, controller.alpha]
}

/// `controller` with the varied gains `gains` (csky, cgnd, alpha) in place of its own, over the
/// `[controller]` defaults `defaults`.
pub(super) fn spec(
    controller: &ControllerSpec,
    defaults: &ControllerSpec,
    gains: [Option<f64>; 3],
) -> ControllerSpec {
    let [csky, cgnd, alpha] = flag_gains(controller);
    ControllerSpec {
        csky: gains[0].or(csky),
        cgnd: gains[1].or(cgnd),
        alpha: gains[2].or(alpha),
        ..*controller
    }
    .or(defaults)
}
