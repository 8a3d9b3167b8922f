use super::*;

fn talk(fw: &mut Firmware<'_>, now: Micros, line: &[u8]) -> heapless::Vec<u8, 256> {
    let mut out = [0u8; 256];
    let mut got = heapless::Vec::new();
    let mut input = line;
    let mut t = now;
    // Offer input until consumed, collecting output, for at most 1 s of simulated time.
    while t < now + 1_000_000 {
        let r = fw.poll(t, input, &mut out, &mut ());
        input = &input[r.consumed..];
        got.extend_from_slice(&out[..r.written]).unwrap();
        if input.is_empty() && !fw.reply_pending() {
            break;
        }
        t += 1_000;
    }
    got
}

#[test]
fn replies_to_basic_commands() {
    let mut fw = Firmware::new(FirmwareConfig::default(), None, Pose::default()).unwrap();
    assert_eq!(&talk(&mut fw, 0, b"B\n")[..], b"b,2,0\r\n");
    assert_eq!(&talk(&mut fw, 0, b"R\n")[..], b"r,0,0\r\n");
    assert_eq!(&talk(&mut fw, 0, b"X\n")[..], b"$\r\n");
    assert_eq!(&talk(&mut fw, 0, b"D,l1,l2,l3\n")[..], b"$\r\n");
    assert_eq!(&talk(&mut fw, 0, b"\x00\xffD\n")[..], b"$\r\n");
    assert_eq!(&talk(&mut fw, 0, b"I,l-5,l7\r\n")[..], b"i\r\n");
    assert_eq!(&talk(&mut fw, 0, b"R\r")[..], b"r,-5,7\r\n");
    assert_eq!(fw.stats().commands, 7);
    assert_eq!(fw.stats().rejected, 3);
}

#[test]
fn link_model_delays_by_the_bytes_on_the_wire() {
    let cfg = FirmwareConfig { link_baud: 115_200, ..FirmwareConfig::default() };
    let mut fw = Firmware::new(cfg, None, Pose::default()).unwrap();
    let mut out = [0u8; 64];
    // "R\n" (2 bytes) + "r,0,0\r\n" (7 bytes) = 90 bits = 781.25 µs: due at 782 µs, sent at the
    // first step boundary after it.
    let r = fw.poll(0, b"R\n", &mut out, &mut ());
    assert_eq!(r.written, 0);
    assert_eq!(fw.next_reply_due(), Some(782));
    assert_eq!(fw.poll(1_000, b"", &mut out, &mut ()).written, 7);
}

#[test]
fn latency_delays_and_blocks_input() {
    let cfg = FirmwareConfig {
        faults: FaultConfig { latency_us: 50_000, ..FaultConfig::NONE },
        ..FirmwareConfig::default()
    };
    let mut fw = Firmware::new(cfg, None, Pose::default()).unwrap();
    let mut out = [0u8; 64];
    let r = fw.poll(0, b"R\nB\n", &mut out, &mut ());
    assert_eq!(r, PollResult { consumed: 2, written: 0 });
    let r = fw.poll(49_000, b"B\n", &mut out, &mut ());
    assert_eq!(r, PollResult { consumed: 0, written: 0 });
    let r = fw.poll(50_000, b"B\n", &mut out, &mut ());
    assert_eq!(r, PollResult { consumed: 2, written: 7 });
    assert_eq!(&out[..7], b"r,0,0\r\n");
    assert_eq!(fw.next_reply_due(), Some(100_000));
}
