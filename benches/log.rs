//! Log reader throughput: 1,000,000 small JSON messages (hx.Pose) from one zstd-compressed MCAP; the
//! per-step cost of logging a run (`log_step`: the channels of `hx sim`'s control tick into a ROS 2 log).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hx::log::msg::Pose;
use hx::log::{LogReader, LogWriter, RunInfo};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

const N: usize = 1_000_000;

fn bench_read(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("million.mcap");
    let mut w = LogWriter::create_json(&path, &RunInfo::new("bench")).expect("create");
    let ch = w.channel::<Pose>("/object/true").expect("channel");
    for i in 0..N {
        let t = i as f64 * 1e-3;
        let iso = Isometry3::from_parts(
            Translation3::new(0.01 * t.sin(), 0.02, 0.1),
            UnitQuaternion::from_euler_angles(0.0, 0.1, t),
        );
        w.write(ch, t, &Pose::from_isometry(t, &iso))
            .expect("write");
    }
    w.finish().expect("finish");
    let mut g = c.benchmark_group("log_read");
    g.sample_size(10);
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("open+read 1M hx.Pose", |b| {
        b.iter(|| {
            let r = LogReader::open(&path).expect("open");
            let msgs = r.read::<Pose>("/object/true").expect("read");
            assert_eq!(msgs.len(), N);
            msgs
        })
    });
    g.finish();
}

/// One `hx sim`-like second: 1000 control ticks of joint states (16 joints, kept at the driver's 333 Hz),
/// fingertips and wrenches (4 fingers), the true and virtual poses, and at 50 Hz the scene (contacts,
/// measured forces, true cones), written through `RunChannels` into a ROS 2 log.
fn bench_step(c: &mut Criterion) {
    use hx::log::msg::{Fingertips, JointState};
    use hx::log::scene::SceneTick;
    use hx::log::{PoseTopic, Resolution, RunChannels, Topics};
    use nalgebra::{Point3, Vector3};
    const TICKS: usize = 1000;
    let dir = tempfile::tempdir().expect("temp dir");
    let fingers: Vec<String> = ["index", "middle", "ring", "thumb"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let names: Vec<String> = (0..16).map(|k| format!("joint_{k}.0")).collect();
    let mut g = c.benchmark_group("log_step");
    g.sample_size(10);
    g.throughput(Throughput::Elements(TICKS as u64));
    g.bench_function("1000 ticks of hx sim's channels", |b| {
        b.iter(|| {
            let path = dir.path().join("step.mcap");
            let mut w = LogWriter::create(&path, &RunInfo::new("bench")).expect("create");
            let topics = Topics {
                command: false,
                events: false,
                tf: false,
                ..Topics::default()
            };
            let mut ch =
                RunChannels::new(&mut w, &fingers, topics, Resolution::Sensor).expect("channels");
            for i in 0..TICKS {
                let t = i as f64 * 1e-3;
                let wobble = |k: usize| 1e-4 * ((i * 7 + k * 13) % 17) as f64;
                let tips: Vec<Point3<f64>> = (0..4)
                    .map(|k| Point3::new(0.05 + wobble(k), 0.02 * k as f64, 0.1))
                    .collect();
                let forces: Vec<Vector3<f64>> = (0..4)
                    .map(|k| Vector3::new(0.1, -1.0 + wobble(k), 0.2))
                    .collect();
                if ch.joints_due(t) {
                    ch.joints(
                        &mut w,
                        &JointState {
                            t,
                            name: names.clone(),
                            position: (0..16).map(|k| 0.3 + wobble(k)).collect(),
                            velocity: (0..16).map(wobble).collect(),
                            effort: (0..16).map(|k| 0.05 + wobble(k)).collect(),
                        },
                    )
                    .expect("joints");
                }
                ch.tips(
                    &mut w,
                    &Fingertips {
                        t,
                        position: tips.iter().map(|p| [p.x, p.y, p.z]).collect(),
                        force: forces.iter().map(|f| [f.x, f.y, f.z]).collect(),
                        touch: vec![true; 4],
                    },
                )
                .expect("tips");
                let iso = Isometry3::from_parts(
                    Translation3::new(0.01 * t.sin(), 0.02, 0.1),
                    UnitQuaternion::from_euler_angles(0.0, 0.1, t),
                );
                ch.pose_at(&mut w, PoseTopic::True, t, &iso).expect("pose");
                ch.pose_at(&mut w, PoseTopic::Virtual, t, &iso)
                    .expect("pose");
                if i % 20 == 0 {
                    ch.display_tick(
                        &mut w,
                        None,
                        &SceneTick {
                            t,
                            contacts: tips.clone(),
                            touch: vec![true; 4],
                            measured: forces.clone(),
                            commanded: Vec::new(),
                            true_cones: (0..4).map(|_| Some((-Vector3::x(), 0.5))).collect(),
                            estimated_cones: Vec::new(),
                        },
                    )
                    .expect("scene");
                }
            }
            w.finish().expect("finish");
        })
    });
    g.finish();
}

criterion_group!(benches, bench_read, bench_step);
criterion_main!(benches);
