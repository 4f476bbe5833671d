use neurointerface::config::RunConfig;
use neurointerface::lanes::{Isa, LaneRun, Portable, simulate_batch_with};
use neurointerface::sim::simulate;
use std::time::Instant;

#[test]
#[ignore]
fn quick_timing() {
    for labels in [3, 5] {
        let configs: Vec<RunConfig> = (0..64)
            .map(|n| {
                let text = format!(
                    "sim: {{duration: 60.0}}\nreference: {{kind: eight}}\ndisturbance: {{mass_change: {{at: 20.0, factor: {}}}}}\ncontroller: {{feedforward: model, pd: {{kd: [{k}, {k}, {k}]}}, fuzzy: {{labels: {labels}, eta: {}}}}}\n",
                    1.0 + 0.2 * (n % 10) as f64, 0.1 + 0.5 * (n % 7) as f64, k = 1.0 + 0.2 * (n % 10) as f64);
                RunConfig::from_yaml_str(&text, "t").unwrap()
            })
            .collect();
        let runs: Vec<LaneRun> = configs
            .iter()
            .map(|c| LaneRun {
                config: c,
                network: None,
            })
            .collect();
        let steps = 64.0 * 3000.0;
        for rep in 0..3 {
            let t = Instant::now();
            for c in &configs {
                std::hint::black_box(simulate(c, None, &mut ()).unwrap());
            }
            let s = t.elapsed().as_secs_f64();
            let mut line = format!(
                "r{} rep {rep}: scalar {:.2} M/s",
                labels * labels * labels,
                steps / s / 1e6
            );
            for isa in [Isa::Avx512, Isa::Avx2, Isa::Portable] {
                let t = Instant::now();
                std::hint::black_box(simulate_batch_with::<Portable>(&runs, isa));
                let l = t.elapsed().as_secs_f64();
                line += &format!(", {isa:?} {:.2} M/s ({:.2}x)", steps / l / 1e6, s / l);
            }
            eprintln!("{line}");
        }
    }
}
