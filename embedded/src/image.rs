//! The plan image, one per map: [`plan_image!`] expands to the statics and the entry point.

/// The robot's width, px (130 mm at the paper's 7.65 mm/px).
pub const ROBOT_WIDTH_PX: f32 = 17.0;

/// `v` rounded to 2 decimals, as `isoc plan` writes `stats.length_px` (`planio::round_to`).
pub fn round2(v: f64) -> f64 {
    libm::round(v * 100.0) / 100.0
}

/// An image that plans the map module `$map` of [`crate::map`] (robot 17 px wide, default
/// parameters, `isoc plan`'s workspace for the map made lean) from static memory and reports over
/// semihosting what the host compares: the length, the waypoint count and hash, the
/// instructions it took and the stack's high-water mark. The lines are `key=value` words after
/// a tag; `scripts/mcu.sh` reads them.
/// The handlers every image needs: SysTick feeds the instruction counter, a hard fault and a
/// panic are reported over semihosting and end QEMU with a failure.
#[macro_export]
macro_rules! runtime_handlers {
    () => {
        #[cortex_m_rt::exception]
        fn SysTick() {
            $crate::clock::on_systick();
        }

        #[cortex_m_rt::exception]
        unsafe fn HardFault(ef: &cortex_m_rt::ExceptionFrame) -> ! {
            cortex_m_semihosting::hprintln!("hardfault: pc={:#010x} lr={:#010x}", ef.pc(), ef.lr());
            cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
            loop {}
        }

        #[panic_handler]
        fn panic(info: &core::panic::PanicInfo) -> ! {
            cortex_m_semihosting::hprintln!("panic: {}", info);
            cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
            loop {}
        }
    };
}

#[macro_export]
macro_rules! plan_image {
    ($map:ident) => {
        use core::ptr::addr_of_mut;

        use cortex_m_rt::entry;
        use cortex_m_semihosting::{debug, hprintln};
        use isoc_core::geometry::Point;
        use isoc_core::grid::bitplane::{plane_words, BitPlane};
        use isoc_core::plan::{plan, LegKind, PlanParams, Waypoint};
        use isoc_core::workspace::{Workspace, WorkspaceLayout};
        use isoc_mcu::image::{round2, ROBOT_WIDTH_PX};
        use isoc_mcu::map::$map as m;
        use isoc_mcu::{clock, hash, stack};

        /// `isoc plan`'s workspace for this map, lean: sized for it, its obstacle runs
        /// counted, the router lean (it keeps no links nor routes), an output of one build
        /// (`auto` builds its winner again), the sure planes as run-length rows, or with
        /// `ISOC_MCU_SURE_PLANES=0` none (every clearance test measured), the coverable set and
        /// the region as run-length rows (their runs, and the sure planes', counted by
        /// `build.rs`), no block index of the obstacle runs, the boundary pieces' region as many
        /// as the map has (counted there too), the order scratch lean (Step A's two planes; the
        /// cost caches emulated in fewer slots where the compact ones do not fit): the same plan
        /// in less RAM and more instructions.
        const LEAN: WorkspaceLayout =
            WorkspaceLayout::for_map(m::WIDTH, m::HEIGHT, ROBOT_WIDTH_PX)
                .with_obstacle_runs(m::RUNS)
                .with_lean_router()
                .with_lean_waypoints()
                .with_run_planes(m::PLANE_RUNS)
                .with_sure_runs(m::SURE_RUNS)
                .without_obstacle_blocks()
                .with_boundary_pieces(m::BOUNDARY_PIECES)
                .with_lean_scratch();
        const LAYOUT: WorkspaceLayout =
            if isoc_mcu::map::SURE_PLANES { LEAN } else { LEAN.without_sure_planes() };
        const MAP_WORDS: usize = plane_words(m::WIDTH, m::HEIGHT);

        const NO_WAYPOINT: Waypoint = Waypoint { p: Point::new(0.0, 0.0), leg: LegKind::Main };

        /// The map's plane, in flash.
        static MAP: [u64; MAP_WORDS] = isoc_mcu::map::words(m::BYTES);
        /// The workspace's arena (every region of `LAYOUT`).
        static mut ARENA: [u64; LAYOUT.arena_words()] = [0; LAYOUT.arena_words()];
        #[cfg_attr(isoc_ccm, link_section = ".ccmbss")]
        static mut OUT: [Waypoint; LAYOUT.max_waypoints] = [NO_WAYPOINT; LAYOUT.max_waypoints];

        #[entry]
        fn main() -> ! {
            // In the CCM (not zeroed at reset), the buffer gets its all-zero initial value here.
            #[cfg(isoc_ccm)]
            // SAFETY: before any reference to it exists; all-zero is its declared value.
            unsafe {
                core::ptr::write_bytes(addr_of_mut!(OUT), 0, 1)
            };
            stack::paint();
            let mut cp = cortex_m::Peripherals::take().expect("core peripherals");
            hprintln!(
                "isoc-mcu: map={} width={} height={} memory={} sure_planes={} workspace={} waypoint_buffer={}",
                m::NAME,
                m::WIDTH,
                m::HEIGHT,
                isoc_mcu::map::MEMORY,
                u8::from(isoc_mcu::map::SURE_PLANES),
                LAYOUT.bytes(),
                LAYOUT.waypoint_bytes()
            );
            // SAFETY: the only references to the statics, taken once, single-threaded.
            let (arena, out) = unsafe { (&mut *addr_of_mut!(ARENA), &mut *addr_of_mut!(OUT)) };
            isoc_mcu::usage::paint(arena, out);
            let map = BitPlane::new(m::WIDTH, m::HEIGHT, &MAP).expect("map plane");
            let params = PlanParams { robot_width_px: ROBOT_WIDTH_PX, ..PlanParams::default() };
            clock::start(&mut cp.SYST);
            let t0 = clock::instructions();
            let result = Workspace::new(&LAYOUT, arena)
                .and_then(|mut ws| plan(&map, &params, &mut ws, out));
            let instructions = clock::instructions() - t0;
            let high_water = stack::high_water();
            match result {
                Ok(s) => {
                    let len = s.stats.length_px;
                    hprintln!(
                        "plan: ok length_px={} length_bits={:#010x} waypoints={} hash={:016x} coverage_pct={} capped={}",
                        round2(f64::from(len)),
                        len.to_bits(),
                        s.waypoints,
                        hash::waypoint_hash(&out[..s.waypoints]),
                        f64::from(s.stats.coverage_pct),
                        u8::from(s.stats.completion_capped)
                    );
                }
                Err(e) => hprintln!("plan: error {}", e),
            }
            hprintln!(
                "measure: instructions={} stack={} stack_region={} stack_exhausted={}",
                instructions,
                high_water,
                stack::size(),
                u8::from(stack::exhausted())
            );
            // what the plan used of each region and of the waypoint buffer, bytes: used/size
            cortex_m_semihosting::hprint!("memory:");
            for b in WorkspaceLayout::REGIONS {
                let used = isoc_mcu::usage::region_used(&LAYOUT, arena, b);
                cortex_m_semihosting::hprint!(" {:?}={}/{}", b, used, LAYOUT.region_bytes(b));
            }
            hprintln!(
                " Waypoints={}/{}",
                isoc_mcu::usage::waypoint_bytes_used(out),
                LAYOUT.waypoint_bytes()
            );
            debug::exit(if result.is_ok() { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
            loop {
                cortex_m::asm::wfi();
            }
        }

        $crate::runtime_handlers!();
    };
}
