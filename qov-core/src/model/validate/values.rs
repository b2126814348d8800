//! Values: each parameter's default against the role the model uses it in, and road delays.

use super::*;

impl<'a> Validator<'a> {
    /// Checks each parameter's default value against the role the model uses it in.
    pub(super) fn check_values(&mut self) {
        for (i, p) in self.ir.parameters.iter().enumerate() {
            if let Err(why) = self.roles[i].check(&p.name.name, p.value) {
                let fix = match self.roles[i] {
                    Role::Damping => "give a value of 0 or more",
                    _ => "give a positive value",
                };
                let mut d = Diagnostic::new(p.value_span, why)
                    .with_label("invalid value")
                    .with_hint(fix);
                if let Some(used) = &self.role_spans[i] {
                    d = d.with_note(used.span, "used");
                }
                self.error(d);
            }
        }
    }

    /// Checks a road channel's delay: a time, its parameters used as delays, its value finite and at least 0.
    pub(super) fn delay(&mut self, delay: &Expr) {
        if let Some(dim) = self.dimension(delay, false)
            && !delay.parameters().is_empty()
            && dim != Dimension::TIME
        {
            self.error(
                Diagnostic::new(
                    delay.span,
                    format!("a delay must be a time (s), this is {}", dim.unit_name()),
                )
                .with_label("expected s")
                .with_hint("e.g. `delay = wheelbase / speed` with wheelbase in m and speed in m/s"),
            );
        }
        for p in delay.parameters() {
            if let Some(&i) = self.params.get(p.name.as_str()) {
                let unit = self.ir.parameters[i].unit;
                self.use_parameter(&p, Role::Delay, unit);
            }
        }
        let params = &self.ir.parameters;
        let value = delay.evaluate(&|n| {
            params
                .iter()
                .find(|p| p.name.name == n)
                .map_or(f64::NAN, |p| p.value)
        });
        if delay
            .parameters()
            .iter()
            .all(|p| self.params.contains_key(p.name.as_str()))
            && !(value.is_finite() && value >= 0.0)
        {
            self.error(
                Diagnostic::new(
                    delay.span,
                    format!("a delay must be a finite time of at least 0 s, this is {value} s"),
                )
                .with_hint("check the signs and values of the parameters in the delay"),
            );
        }
    }
}
