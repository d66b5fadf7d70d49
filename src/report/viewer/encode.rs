//! Numbers as the page stores them: integers times a power-of-ten
//! quantum, `{"q": quantum, "v": [integers]}`, so that a coordinate costs
//! its significant digits and no more (`123457` for `0.123457`), and the
//! rounding error is known: at most `q / 2` per number.

use serde_json::{Value, json};

/// The power of ten that keeps `digits` significant digits of
/// `magnitude`: `10^(floor(log10 magnitude) - digits + 1)`; 1 for a
/// magnitude that is zero or not finite (nothing to resolve).
pub(super) fn quantum(magnitude: f64, digits: i32) -> f64 {
    if !(magnitude.is_finite() && magnitude > 0.0) {
        return 1.0;
    }
    10f64.powi(magnitude.log10().floor() as i32 - digits + 1)
}

/// `values` in units of `quantum`, rounded to the nearest integer.
pub(super) fn ints(values: impl IntoIterator<Item = f64>, quantum: f64) -> Vec<i64> {
    values
        .into_iter()
        .map(|x| (x / quantum).round() as i64)
        .collect()
}

/// `{"q": quantum, "v": ints(values, quantum)}`.
pub(super) fn quantised(values: impl IntoIterator<Item = f64>, quantum: f64) -> Value {
    json!({ "q": quantum, "v": ints(values, quantum) })
}

/// `values` with `digits` significant digits of the largest magnitude.
pub(super) fn significant(values: &[f64], digits: i32) -> Value {
    let largest = values.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    quantised(values.iter().copied(), quantum(largest, digits))
}

/// JSON text that can stand inside a `<script>` element: every `<`, which
/// JSON has only inside strings, written as the escape `\u003c` (no
/// `</script>` or `<!--` can end or bend the element).
pub(super) fn script_safe(json: &Value) -> String {
    json.to_string().replace('<', "\\u003c")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quanta_keep_the_asked_digits() {
        assert_eq!(quantum(0.65, 7), 1e-7);
        assert_eq!(quantum(2.0, 7), 1e-6);
        assert_eq!(quantum(12.5, 3), 0.1);
        assert_eq!(quantum(0.0, 5), 1.0);
        assert_eq!(
            ints([0.1234567, -0.5e-7, 0.65], 1e-7),
            [1234567, -1, 6500000]
        );
        // The rounding error is at most half a quantum.
        let q = quantum(3.7, 6);
        for x in [3.7, -1.234567891, 0.000123456] {
            let back = ints([x], q)[0] as f64 * q;
            assert!((back - x).abs() <= 0.5 * q * (1.0 + 1e-9), "{x}");
        }
    }

    #[test]
    fn script_safe_json_cannot_close_the_script() {
        let v = json!({ "name": "</script><!--" });
        let text = script_safe(&v);
        assert!(!text.contains('<'), "{text}");
        let back: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back, v);
    }
}
