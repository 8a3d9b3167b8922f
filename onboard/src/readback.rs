//! The on-board plan as a mission transfer, frame by frame, for [`Body::PlanRead`]: the same
//! header, chunks and end (CRC-32 of every move) a host would send to have the robot drive
//! those moves, so the host reassembles it with the protocol's own `MissionAssembler`.

use khepera_protocol::frame::{
    Body, Crc32, MissionChunk, MissionHeader, TransferEnd, WireMove, MISSION_CHUNK_MOVES,
};
#[cfg(feature = "planner")]
use khepera_protocol::{
    frame::MapHeader,
    motion::{DriveConfig, TargetCommand},
};

/// The read-back header of a plan of `map` compiled for `drive` into `moves`: the map's id,
/// the start cell's centre in mm and the start heading, driven with `F` and `drive`'s profile.
/// Only a robot that plans (`planner`) has a plan to read back.
#[cfg(feature = "planner")]
pub(crate) fn header(map: &MapHeader, drive: &DriveConfig, moves: &[WireMove]) -> MissionHeader {
    let res = map.resolution_mm;
    MissionHeader {
        mission_id: map.map_id,
        moves: moves.len() as u32,
        target: match drive.target {
            TargetCommand::Profiled => 0,
            TargetCommand::Direct => 1,
        },
        max_speed: drive.max_speed,
        acc: drive.acc,
        start_x_mm: (f32::from(map.start_x) + 0.5) * res,
        start_y_mm: (f32::from(map.start_y) + 0.5) * res,
        start_heading_rad: map.start_heading_rad,
    }
}

/// Frame `index` of the read-back transfer of `moves` under `header`; `None` past its end.
pub(crate) fn frame(header: &MissionHeader, moves: &[WireMove], index: u16) -> Option<Body> {
    let chunks = moves.len().div_ceil(MISSION_CHUNK_MOVES);
    let i = usize::from(index);
    if i == 0 {
        Some(Body::MissionHeader(*header))
    } else if i <= chunks {
        let k = i - 1;
        let part = &moves[k * MISSION_CHUNK_MOVES..moves.len().min((k + 1) * MISSION_CHUNK_MOVES)];
        let moves = heapless::Vec::from_slice(part).ok()?;
        Some(Body::MissionChunk(MissionChunk { index: k as u16, moves }))
    } else if i == chunks + 1 {
        let mut crc = Crc32::new();
        for m in moves {
            crc.update(&m.crc_bytes());
        }
        Some(Body::MissionEnd(TransferEnd {
            id: header.mission_id,
            chunks: chunks as u16,
            crc32: crc.finish(),
        }))
    } else {
        None
    }
}
