//! no_std canary: compiles a plan, encodes and re-parses its commands, sends it as Q frames to a
//! `Receiver` - all from stack memory, with its own panic handler and no allocator.
#![no_std]
use core::panic::PanicInfo;
use khepera_protocol::{frame, line, motion, text};

#[no_mangle]
pub extern "C" fn khepera_protocol_canary(out: *mut u8, n: usize) -> i32 {
    // SAFETY: the caller passes a valid buffer of n bytes.
    let out = unsafe { core::slice::from_raw_parts_mut(out, n) };
    let plan = [(0.0, 0.0), (100.0, 0.0), (100.0, 50.0)];
    let mut moves = [motion::Move::ZERO; 8];
    let cfg = motion::DriveConfig::default();
    let Ok(stats) = motion::compile(&plan, Some(0.3), &cfg, &mut moves) else { return -1 };
    let mut r = line::LineReader::<{ text::MAX_LINE }>::new();
    let mut total = 0;
    for m in &moves[..stats.moves] {
        let Ok(k) = text::encode_command(&m.command(&cfg), out) else { return -2 };
        for &b in &out[..k] {
            if let Some(line::LineEvent::Line(l)) = r.push(b) {
                if text::parse_command(l).is_err() {
                    return -3;
                }
            }
        }
        total += k;
    }
    let Ok(fr) = frame::MissionFrames::new(1, &moves[..stats.moves], &cfg, motion::Pose::default())
    else {
        return -4;
    };
    let mut bits = [0u8; 8];
    let mut wm = [frame::WireMove::default(); 8];
    let mut rx = frame::Receiver::new(&mut bits, &mut wm);
    let mut q = [0u8; frame::MAX_Q_LINE + 1];
    for (i, b) in fr.enumerate() {
        let Ok(k) = frame::encode_q_line(&frame::Envelope::new(i as u16, b), &mut q) else {
            return -5;
        };
        let _ = rx.handle_line(&q[..k - 1]);
    }
    if rx.mission.mission().is_none() {
        return -6;
    }
    total as i32
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}
