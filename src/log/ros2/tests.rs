use super::*;

#[test]
fn wire_forms_encode_as_the_owned_messages() {
    let h = Header::new(3.25, "palm_link");
    let wh = wire::Header::new(3.25, "palm_link");
    let names = vec!["joint_0.0".to_string(), "joint_1.0".to_string()];
    let (p, v, e) = (vec![0.5, -1.25], vec![1e-6, 0.0], vec![]);
    let owned = JointState {
        header: h.clone(),
        name: names.iter().map(|n| n.as_str().into()).collect(),
        position: p.clone(),
        velocity: v.clone(),
        effort: e.clone(),
    };
    let borrowed = wire::JointState {
        header: wh,
        name: &names,
        position: &p,
        velocity: &v,
        effort: &e,
    };
    assert_eq!(encode(&owned).unwrap(), encode(&borrowed).unwrap());
    let pose = RosPose::new(&[0.1, 0.2, 0.3], &[0.0, 0.0, 0.6, 0.8]);
    assert_eq!(
        encode(&PoseStamped {
            header: h.clone(),
            pose
        })
        .unwrap(),
        encode(&wire::PoseStamped { header: wh, pose }).unwrap()
    );
    let wrench = Wrench {
        force: Point::from_array(&[1.0, -2.0, 0.5]),
        torque: Point::default(),
    };
    assert_eq!(
        encode(&WrenchStamped {
            header: h.clone(),
            wrench
        })
        .unwrap(),
        encode(&wire::WrenchStamped { header: wh, wrench }).unwrap()
    );
    let pts = vec![Point::from_array(&[0.01, 0.02, 0.03]); 3];
    let touch = vec![true, false, true];
    assert_eq!(
        encode(&RosFingertips {
            header: h,
            t: 3.25,
            position: pts.clone(),
            touch: touch.clone()
        })
        .unwrap(),
        encode(&wire::Fingertips {
            header: wh,
            t: 3.25,
            position: &pts,
            touch: &touch
        })
        .unwrap()
    );
}

#[test]
fn the_wire_tf_message_encodes_as_the_owned_one() {
    let a = nalgebra::Isometry3::translation(0.1, -0.2, 0.03);
    let b = nalgebra::Isometry3::rotation(nalgebra::Vector3::new(0.0, 0.3, 0.0));
    let owned = TfMessage {
        transforms: vec![
            TransformStamped::new(1.5, "palm_link", "link_1.0", &a),
            TransformStamped::new(1.5, "world", "cone_true_index", &b),
        ],
    };
    let transforms: Vec<wire::TransformStamped> = owned
        .transforms
        .iter()
        .map(|t| wire::TransformStamped {
            header: wire::Header::new(1.5, &t.header.frame_id.0),
            child_frame_id: &t.child_frame_id.0,
            transform: t.transform,
        })
        .collect();
    let borrowed = wire::TfMessage {
        transforms: &transforms,
    };
    assert_eq!(encode(&owned).unwrap(), encode(&borrowed).unwrap());
    let empty = wire::TfMessage { transforms: &[] };
    assert_eq!(
        encode(&TfMessage::default()).unwrap(),
        encode(&empty).unwrap()
    );
}

#[test]
fn stamped_f64s_read_what_serde_reads() {
    let pose = PoseStamped {
        header: Header::new(12.345_678_9, "palm_link"),
        pose: RosPose::new(&[0.1, -0.2, 3e-7], &[0.5, -0.5, 0.25, 0.625]),
    };
    for frame in ["palm_link", "", "a", "abcdefg", "\u{e9}t\u{e9}"] {
        let mut p = pose.clone();
        p.header.frame_id = frame.into();
        let bytes = encode(&p).unwrap();
        let (stamp, v) = decode_stamped_f64s::<7>(&bytes).unwrap();
        let d: PoseStamped = decode_raw(&bytes).unwrap();
        assert_eq!(stamp, d.header.stamp);
        let q = d.pose.quaternion();
        let x = d.pose.position.array();
        assert_eq!(v, [x[0], x[1], x[2], q[0], q[1], q[2], q[3]]);
    }
    let w = WrenchStamped {
        header: Header::new(0.001, "palm_link"),
        wrench: Wrench {
            force: Point::from_array(&[1.5, -0.25, 1e-4]),
            torque: Point::default(),
        },
    };
    let bytes = encode(&w).unwrap();
    let (stamp, v) = decode_stamped_f64s::<6>(&bytes).unwrap();
    assert_eq!(stamp, w.header.stamp);
    assert_eq!(v, [1.5, -0.25, 1e-4, 0.0, 0.0, 0.0]);
    // what the fast path leaves to serde: truncated, big endian, a frame id that is not UTF-8
    assert!(decode_stamped_f64s::<6>(&bytes[..bytes.len() - 1]).is_none());
    let mut be = bytes.clone();
    be[1] = 0;
    assert!(decode_stamped_f64s::<6>(&be).is_none());
    let mut bad = bytes.clone();
    bad[16] = 0xff;
    assert!(decode_stamped_f64s::<6>(&bad).is_none());
    assert!(decode_raw::<WrenchStamped>(&bad).is_err());
    // a declared length past the end
    let mut long = bytes;
    long[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(decode_stamped_f64s::<6>(&long).is_none());
}

#[test]
fn schema_text_lists_each_dependency_once_after_a_separator() {
    let s = defs::TF_MESSAGE.schema_text();
    assert!(s.starts_with("geometry_msgs/TransformStamped[] transforms\n"));
    for dep in [
        "geometry_msgs/TransformStamped",
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/Transform",
        "geometry_msgs/Vector3",
        "geometry_msgs/Quaternion",
    ] {
        assert_eq!(s.matches(&format!("MSG: {dep}\n")).count(), 1, "{dep}: {s}");
    }
    assert_eq!(s.matches(SEPARATOR).count(), 6);
    assert!(!s.contains("Point"));
}

#[test]
fn round_trips_and_truncation_is_an_error() {
    let m = RosTipCommand {
        header: Header::new(1.25, "palm_link"),
        t: 1.25,
        force: vec![Point {
            x: 1.0,
            y: -2.0,
            z: 0.5,
        }],
        status: "solved".into(),
        solve_time_s: 0.0,
    };
    let b = encode(&m).unwrap();
    assert_eq!(&b[..4], &[0, 1, 0, 0]);
    assert_eq!(decode::<RosTipCommand>(&b, "f", "x").unwrap(), m);
    for n in [0, 3, 10, b.len() - 9] {
        assert!(decode::<RosTipCommand>(&b[..n], "f", "x").is_err(), "{n}");
    }
    assert_eq!(Time::from_secs(1.25).nanos(), 1_250_000_000);
    assert_eq!(Time::from_secs(2.000_000_001), Time { sec: 2, nanosec: 1 });
}

#[test]
fn a_huge_sequence_length_is_an_error_without_a_huge_allocation() {
    // header: stamp, frame_id "" (length 1, NUL), then `t` aligned to 8, then the force count
    let m = RosTipCommand::default();
    let mut b = encode(&m).unwrap();
    // the force sequence's count follows t (8 bytes at body offset 16): body offset 24
    let at = 4 + 24;
    b[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let e = decode::<RosTipCommand>(&b, "f.mcap: /hand/command", "hx_msgs/msg/TipCommand")
        .unwrap_err()
        .to_string();
    assert!(e.contains("f.mcap: /hand/command"), "{e}");
    // a huge string length
    let mut b = encode(&m).unwrap();
    let at = 4 + 8;
    b[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(decode::<RosTipCommand>(&b, "f", "x").is_err());
}
