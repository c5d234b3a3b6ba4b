//! Signals: SIGTERM and SIGINT stop a run at the end of its step with a checkpoint while a
//! loop polls for them, and end the process at once outside one.

/// The name of a signal a run stops on.
pub fn signal_name(signal: i32) -> String {
    match signal {
        libc::SIGTERM => "SIGTERM".into(),
        libc::SIGINT => "SIGINT (Ctrl-C)".into(),
        s => format!("signal {s}"),
    }
}

/// A flag that SIGTERM and SIGINT set to their number: a run polls it once a step, and a
/// study forwards it to its cases, while a [`Polling`] guard lives. Then the process is
/// not killed by them; a second signal changes nothing (the step, then the checkpoint, is
/// seconds away at most), so that a study's forwarded SIGTERM on top of the terminal's
/// SIGINT cannot cut a checkpoint short. Outside such a loop (meshing, post-processing),
/// they end the process at once, as by default (exit 143, 130): nothing is half written,
/// every output being written whole and renamed into place.
pub fn stop_on_signals() -> std::io::Result<std::sync::Arc<std::sync::atomic::AtomicUsize>> {
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    for sig in [libc::SIGTERM, libc::SIGINT] {
        signal_hook::flag::register_conditional_default(sig, std::sync::Arc::clone(unpolled()))?;
        signal_hook::flag::register_usize(sig, std::sync::Arc::clone(&flag), sig as usize)?;
    }
    Ok(flag)
}

/// True while no loop polls the stop flag ([`stop_on_signals`]).
fn unpolled() -> &'static std::sync::Arc<std::sync::atomic::AtomicBool> {
    static UNPOLLED: std::sync::OnceLock<std::sync::Arc<std::sync::atomic::AtomicBool>> =
        std::sync::OnceLock::new();
    UNPOLLED.get_or_init(|| std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true)))
}

/// While it lives, a loop polls the stop flag of [`stop_on_signals`]: SIGTERM and SIGINT
/// set it instead of ending the process.
pub struct Polling(());

impl Polling {
    pub fn start() -> Polling {
        unpolled().store(false, std::sync::atomic::Ordering::SeqCst);
        Polling(())
    }
}

impl Drop for Polling {
    fn drop(&mut self) {
        unpolled().store(true, std::sync::atomic::Ordering::SeqCst);
    }
}
