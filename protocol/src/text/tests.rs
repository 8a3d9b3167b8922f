use super::*;

fn enc_c(c: Command) -> ([u8; MAX_COMMAND_LEN], usize) {
    let mut b = [0u8; MAX_COMMAND_LEN];
    let n = encode_command(&c, &mut b).unwrap();
    (b, n)
}

#[test]
fn exact_command_framing() {
    let cases: [(Command, &[u8]); 19] = [
        (Command::Braitenberg(2), b"A,2\n"),
        (Command::Version, b"B\n"),
        (Command::Configure { index: 3, value: -7 }, b"C,3,d-7\n"),
        (Command::SetSpeed { left: 20000, right: 20000 }, b"D,l20000,l20000\n"),
        (Command::ReadSpeed, b"E\n"),
        (Command::MoveTo { left: -5, right: 6 }, b"F,l-5,l6\n"),
        (Command::Ultrasound(3), b"G,3\n"),
        (Command::Pid { loop_: 1, kp: 600, ki: 20, kd: 30 }, b"H,d1,d600,d20,d30\n"),
        (Command::SetPosition { left: 0, right: 0 }, b"I,l0,l0\n"),
        (Command::SpeedProfile { max_speed: 15000, acc: 10 }, b"J,l15000,l10\n"),
        (Command::Led { led: 1, state: 0 }, b"K,1,0\n"),
        (Command::OpenLoop { left: 1, right: -1 }, b"L,l1,l-1\n"),
        (Command::ResetMotors, b"M\n"),
        (Command::Proximity, b"N\n"),
        (Command::Ambient, b"O\n"),
        (Command::MoveToDirect { left: 9, right: 8 }, b"P,l9,l8\n"),
        (Command::ReadPosition, b"R\n"),
        (Command::Battery(5), b"V,5\n"),
        (Command::ResetTimestamp, b"Z\n"),
    ];
    for (c, want) in cases {
        let (b, n) = enc_c(c);
        assert_eq!(&b[..n], want, "{c:?}");
        assert_eq!(c.wire_len(), n);
        assert_eq!(parse_command(&want[..want.len() - 1]), Ok(c));
    }
}

#[test]
fn exact_reply_framing() {
    let mut b = [0u8; MAX_REPLY_LEN];
    let n = encode_reply(&Reply::Position { left: 123, right: -4 }, &mut b).unwrap();
    assert_eq!(&b[..n], b"r,123,-4\r\n");
    let n = encode_reply(&Reply::Unknown, &mut b).unwrap();
    assert_eq!(&b[..n], b"$\r\n");
    let n = encode_reply(&Reply::Battery { value: -12, aux: Some(3) }, &mut b).unwrap();
    assert_eq!(&b[..n], b"v,-12,3\r\n");
    assert_eq!(parse_reply(b"v,87"), Ok(Reply::Battery { value: 87, aux: None }));
    assert_eq!(
        parse_reply(b"n,1,2,3,4,5,6,7,8,9,10,1023,77"),
        Ok(Reply::Proximity { values: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 1023], timestamp: 77 })
    );
}

#[test]
fn max_lengths_hold() {
    let c = Command::Pid { loop_: 255, kp: i16::MIN, ki: i16::MIN, kd: i16::MIN };
    assert_eq!(c.wire_len(), 31);
    let c = Command::SetSpeed { left: i32::MIN, right: i32::MIN };
    assert!(c.wire_len() <= MAX_COMMAND_LEN);
    let e = Echo { distance: u16::MAX, amplitude: u16::MAX, timestamp: u32::MAX };
    let r = Reply::Ultrasound { echoes: u16::MAX, echo: [e; US_ECHOES], noise: u16::MAX };
    assert_eq!(r.wire_len(), MAX_REPLY_LEN);
    let r = Reply::Proximity { values: [u16::MAX; IR_SENSORS], timestamp: u32::MAX };
    assert!(r.wire_len() <= MAX_REPLY_LEN);
}

#[test]
fn small_buffer_is_an_error() {
    let mut b = [0u8; 5];
    assert_eq!(
        encode_command(&Command::SetSpeed { left: 1, right: 1 }, &mut b),
        Err(EncodeError::BufferTooSmall)
    );
    assert_eq!(encode_command(&Command::Version, &mut b), Ok(2));
}

#[test]
fn malformed_commands() {
    assert_eq!(parse_command(b""), Err(ParseError::Empty));
    assert_eq!(parse_command(b"X"), Err(ParseError::UnknownLetter(b'X')));
    assert_eq!(parse_command(b"d"), Err(ParseError::UnknownLetter(b'd')));
    assert_eq!(parse_command(b"DD,l1,l2"), Err(ParseError::BadHeader));
    assert_eq!(parse_command(b",1"), Err(ParseError::BadHeader));
    assert_eq!(parse_command(b"D,l1"), Err(ParseError::MissingField));
    assert_eq!(parse_command(b"D,l1,l2,l3"), Err(ParseError::ExtraField));
    assert_eq!(parse_command(b"B,"), Err(ParseError::ExtraField));
    assert_eq!(parse_command(b"D,l1,"), Err(ParseError::BadNumber));
    assert_eq!(parse_command(b"D,lx,l1"), Err(ParseError::BadNumber));
    assert_eq!(parse_command(b"D,l-,l1"), Err(ParseError::BadNumber));
    assert_eq!(parse_command(b"D,f1.0,l1"), Err(ParseError::BadNumber));
    assert_eq!(parse_command(b"D,l2147483648,l1"), Err(ParseError::OutOfRange));
    assert_eq!(parse_command(b"C,1,d40000"), Err(ParseError::OutOfRange));
    assert_eq!(parse_command(b"A,256"), Err(ParseError::OutOfRange));
    assert_eq!(parse_command(b"A,-1"), Err(ParseError::OutOfRange));
    assert_eq!(parse_command(b"D,l99999999999999999999,l1"), Err(ParseError::OutOfRange));
    assert_eq!(parse_command(b"Q,00"), Err(ParseError::FrameLine));
    // Lenient prefixes.
    assert_eq!(parse_command(b"D,20,+30"), Ok(Command::SetSpeed { left: 20, right: 30 }));
    assert_eq!(parse_command(b"A,d1"), Ok(Command::Braitenberg(1)));
    assert_eq!(parse_command(b"D,l-2147483648,d-32768").ok().map(|c| c.letter()), Some(b'D'));
}

#[test]
fn frame_lines() {
    assert!(is_frame_line(b"Q,0011"));
    assert!(is_frame_line(b"q,ok"));
    assert!(is_frame_line(b"Q"));
    assert!(!is_frame_line(b"QQ"));
    assert!(!is_frame_line(b"R"));
}
