//! Clients in other languages: the Python example follows a running lab's drones
//! through the generated `ctypes` bindings; iceoryx2 refuses a publisher whose
//! payload type disagrees with `MocapPose`; a sample whose `bool` or enum byte
//! names no value is rejected and counted, never delivered.

use std::process::{Command, Stdio};

use fleetlab_tests::{Observer, TestRun, binary, scenario, workspace_root};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
use ipc_schema::{Byte, FixedName, Header, MissionCommand, MissionCommandKind, MocapPose, Pose};
use runtime::ports::{Publisher, Subscriber};

/// Whether `python3` can import the `iceoryx2` package.
fn python_iceoryx2() -> bool {
    Command::new("python3")
        .args(["-c", "import iceoryx2"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|status| status.success())
}

#[test]
fn the_python_example_follows_the_drones_of_a_running_lab() {
    if !python_iceoryx2() {
        eprintln!(
            "skipped: python iceoryx2 binding not installed (pip install 'iceoryx2==0.10.*')"
        );
        return;
    }
    let mut run = TestRun::new("pythonmocap");
    let mut observer = Observer::new(&run);
    let mut lab = run.lab_run(&scenario("leader-follower.toml"));
    lab.args(["--mode", "realtime"]);
    run.spawn("lab", lab);
    // The world ticks: its services exist and `run.json` is written.
    observer.await_tick(1);

    let env = Command::new(binary("lab"))
        .arg("env")
        .arg(run.lab_dir())
        .output()
        .expect("lab env");
    assert!(
        env.status.success(),
        "{}",
        String::from_utf8_lossy(&env.stderr)
    );
    let mut script = Command::new("python3");
    script
        .arg(workspace_root().join("examples/python/follow_mocap.py"))
        .args(["--count", "5", "--timeout", "20"]);
    for line in String::from_utf8(env.stdout).expect("utf-8").lines() {
        let (name, value) = line
            .strip_prefix("export ")
            .and_then(|l| l.split_once('='))
            .unwrap_or_else(|| panic!("not an export line: {line}"));
        script.env(name, value.trim_matches('\''));
    }
    let out = script.output().expect("run the example");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.starts_with("following qdrone in run "), "{stdout}");
    // Only the drone: the leader-follower scenario's ground robot is not followed.
    let poses: Vec<&str> = stdout.lines().skip(1).collect();
    assert!(poses.len() >= 5, "{stdout}");
    for pose in &poses {
        assert!(pose.starts_with("qdrone t="), "{stdout}");
    }
    assert!(poses.iter().any(|p| p.ends_with(" tracked")), "{stdout}");

    run.signal("lab", libc::SIGINT);
    run.wait("lab");
}

/// `MocapPose`'s type name, short by a word.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("fleetlab::MocapPose")]
#[repr(C)]
struct WrongSize {
    words: [u64; 15],
}

/// `MocapPose`'s type name and size, aligned to 16 bytes (it is to 8).
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("fleetlab::MocapPose")]
#[repr(C)]
struct WrongAlignment {
    words: [u128; 8],
}

/// `MocapPose`'s type name and size, aligned to 1 byte.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("fleetlab::MocapPose")]
#[repr(C)]
struct ByteAligned {
    bytes: [u8; 128],
}

#[test]
fn iceoryx2_refuses_a_publisher_whose_mocap_pose_has_the_wrong_size_or_a_stricter_alignment() {
    let run = TestRun::new("wrongtype");
    let ctx = run.join("world");
    let spec = ipc_schema::services::mocap("qdrone");
    let _lab_side = Publisher::new(&ctx, &spec).expect("the lab's publisher");
    let foreign = run.join("foreign");
    let name = ServiceName::new(&spec.name).expect("service name");
    let wrong_size = foreign
        .node
        .service_builder(&name)
        .publish_subscribe::<WrongSize>()
        .open()
        .map(|_| ());
    let wrong_alignment = foreign
        .node
        .service_builder(&name)
        .publish_subscribe::<WrongAlignment>()
        .open()
        .map(|_| ());
    for refused in [wrong_size, wrong_alignment] {
        assert!(
            matches!(refused, Err(PublishSubscribeOpenError::IncompatibleTypes)),
            "{refused:?}"
        );
    }
    // A weaker alignment is compatible (the service's samples are aligned to 8),
    // and harmless: with no implicit padding, a packed layout (`_pack_ = 1` in
    // ctypes) has the same offsets.
    let byte_aligned = foreign
        .node
        .service_builder(&name)
        .publish_subscribe::<ByteAligned>()
        .open();
    assert!(byte_aligned.is_ok(), "{byte_aligned:?}");
    let right = foreign
        .node
        .service_builder(&name)
        .publish_subscribe::<MocapPose>()
        .open();
    assert!(right.is_ok(), "{right:?}");
}

#[test]
fn a_sample_whose_enum_or_bool_byte_names_no_value_is_rejected_and_counted() {
    let run = TestRun::new("invalidbyte");
    let ctx = run.join("mission-server");
    let spec = ipc_schema::services::mission_command("qbot");
    let mut orders = Subscriber::new(&ctx, &spec).expect("subscriber");
    let mut publisher = Publisher::new(&ctx, &spec).expect("publisher");
    let order = |kind: Byte<MissionCommandKind>| MissionCommand {
        kind,
        target: [1.0, 2.0, 0.0],
        ..MissionCommand::default()
    };
    publisher
        .send(order(Byte::from_raw(9)), 0)
        .expect("send an unknown kind");
    publisher
        .send(order(MissionCommandKind::GotoWaypoint.into()), 0)
        .expect("send a goto");
    let delivered = orders.receive(&ctx, 1).expect("receive").expect("the goto");
    assert!(delivered.kind == MissionCommandKind::GotoWaypoint);
    assert_eq!(orders.receive(&ctx, 1).expect("receive"), None);
    let counts = orders.counts();
    assert_eq!(
        (counts.taken, counts.invalid_drops, counts.delivered),
        (2, 1, 1),
        "{counts:?}"
    );

    let spec = ipc_schema::services::mocap("qdrone");
    let mut poses = Subscriber::new(&ctx, &spec).expect("subscriber");
    let mut mocap = Publisher::new(&ctx, &spec).expect("publisher");
    let pose = MocapPose {
        header: Header::default(),
        body: FixedName::new("qdrone").expect("name"),
        pose: Pose::default(),
        valid: Byte::from_raw(0xff),
        ..MocapPose::default()
    };
    mocap.send(pose, 0).expect("send");
    assert_eq!(poses.receive(&ctx, 1).expect("receive"), None);
    assert_eq!(poses.counts().invalid_drops, 1, "{:?}", poses.counts());
}
