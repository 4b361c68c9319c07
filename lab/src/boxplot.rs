//! Box plots as SVG: one box per group (the quartiles, the median, whiskers to the farthest
//! values within 1.5 interquartile ranges, the values beyond as dots), with a reference line,
//! for the sweep's ratios.

use launch::stats::quantile;
use std::fmt::Write;

/// An SVG of one box per `(name, values)` group, titled `title`, with a dashed line at
/// `reference` (1.0 for a ratio: below it, better). Groups without values get no box.
pub fn render(title: &str, groups: &[(String, Vec<f64>)], reference: f64) -> String {
    const ROW: f64 = 26.0;
    const LEFT: f64 = 250.0;
    const WIDTH: f64 = 800.0;
    let plot_w = WIDTH - LEFT - 30.0;
    let mut values: Vec<f64> = groups.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    values.push(reference);
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = (hi - lo).max(1e-9);
    // a little room either side, not below zero for values that cannot be
    let (lo, hi) = (
        if lo >= 0.0 {
            (lo - 0.05 * span).max(0.0)
        } else {
            lo - 0.05 * span
        },
        hi + 0.05 * span,
    );
    let x = |v: f64| LEFT + (v - lo) / (hi - lo) * plot_w;
    let height = 60.0 + ROW * groups.len() as f64 + 40.0;
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" font-family="sans-serif" font-size="12">
<rect width="100%" height="100%" fill="white"/>
<text x="10" y="22" font-size="14">{title}</text>
"#
    );
    let top = 40.0;
    let bottom = top + ROW * groups.len() as f64;
    let _ = writeln!(
        s,
        r##"<line x1="{0:.1}" y1="{top}" x2="{0:.1}" y2="{bottom}" stroke="#888" stroke-dasharray="4 3"/>"##,
        x(reference)
    );
    for (i, (name, v)) in groups.iter().enumerate() {
        let y = top + ROW * (i as f64 + 0.5);
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{name} (n = {})</text>"#,
            LEFT - 8.0,
            y + 4.0,
            v.len()
        );
        if v.is_empty() {
            continue;
        }
        let mut v = v.clone();
        v.sort_by(f64::total_cmp);
        let (q1, med, q3) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75));
        let reach = 1.5 * (q3 - q1);
        let low = v.iter().copied().find(|&a| a >= q1 - reach).unwrap_or(q1);
        let high = v
            .iter()
            .rev()
            .copied()
            .find(|&a| a <= q3 + reach)
            .unwrap_or(q3);
        let h = ROW * 0.6;
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#333"/>
<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{h:.1}" fill="#9ec5f0" stroke="#1f5fd6"/>
<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#0b2f6b" stroke-width="2"/>"##,
            x(low),
            x(high),
            x(q1),
            y - h / 2.0,
            (x(q3) - x(q1)).max(1.0),
            x(med),
            y - h / 2.0,
            x(med),
            y + h / 2.0
        );
        for &a in v.iter().filter(|&&a| a < low || a > high) {
            let _ = writeln!(
                s,
                r##"<circle cx="{:.1}" cy="{y:.1}" r="2" fill="#c0392b"/>"##,
                x(a)
            );
        }
    }
    for k in 0..=4 {
        let v = lo + (hi - lo) * k as f64 / 4.0;
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{v:.2}</text>"#,
            x(v),
            bottom + 18.0
        );
    }
    s += "</svg>\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_per_group_with_outliers_as_dots() {
        let groups = vec![
            ("a".to_string(), vec![0.8, 0.9, 0.9, 1.0, 0.85, 3.0]),
            ("empty".to_string(), vec![]),
        ];
        let svg = render("ratios", &groups, 1.0);
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert_eq!(svg.matches("<rect x=").count(), 1, "{svg}");
        // 3.0 lies beyond 1.5 IQR: a dot
        assert_eq!(svg.matches("<circle").count(), 1, "{svg}");
        assert!(svg.contains("a (n = 6)") && svg.contains("empty (n = 0)"));
    }
}
