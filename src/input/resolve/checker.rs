//! The field-error collector every resolver writes into (`Checker`), and how a message shows
//! a number.

use crate::input::request::FieldError;

/// Collects field errors while walking a request.
#[derive(Default)]
pub(crate) struct Checker {
    pub errors: Vec<FieldError>,
}

impl Checker {
    pub fn fail(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.errors.push(FieldError {
            field: field.into(),
            message: message.into(),
        });
    }
    /// `lo < x <= hi` (open below) or `lo <= x <= hi` (closed).
    pub fn range(&mut self, field: &str, x: f64, lo: f64, lo_open: bool, hi: f64) -> bool {
        let ok = x.is_finite() && (if lo_open { x > lo } else { x >= lo }) && x <= hi;
        if !ok {
            let lo_s = if lo_open {
                format!("> {lo}")
            } else {
                format!(">= {lo}")
            };
            let hi_s = if hi.is_finite() {
                format!(" and <= {hi}")
            } else {
                String::new()
            };
            self.fail(field, format!("must be {lo_s}{hi_s}, got {x}"));
        }
        ok
    }
}

/// `x` with at most 4 decimals and no trailing zeros (12.9, 30, 0.0001): how a message shows a
/// value that went through unit arithmetic (30 km/h → m/s → km/h is 30.000000000000004).
pub(crate) fn fmt_num(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}
