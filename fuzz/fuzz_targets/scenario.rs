//! A scenario (extra static and moving obstacles): any text gives a scenario or an error, never
//! a panic; an accepted scenario's obstacles have finite positions at every time.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    let Ok(scenario) = sim_base::Scenario::parse(text, std::path::Path::new("scenario.toml")) else {
        return;
    };
    for o in &scenario.obstacles {
        for t in [0.0, 0.05, 1.0, 60.0, 3600.0] {
            let (x, y) = o.position(t);
            assert!(
                x.is_finite() && y.is_finite(),
                "{o:?} at t = {t}: ({x}, {y})"
            );
        }
    }
});
