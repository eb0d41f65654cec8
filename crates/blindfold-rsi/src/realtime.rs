//! Real time on a real cell: SCHED_FIFO for the streamer thread and locked memory for the
//! process, where the system allows them, with a message that says what to change where it does
//! not. The streamer must answer every robot cycle (4 ms); an ordinary thread on a loaded host
//! misses some (173 of 15,000 in one loaded run), and each miss makes the robot repeat or drop a
//! correction.

/// Puts the calling thread under SCHED_FIFO at `priority` (1..=99; the thread-priority crate
/// maps it onto the system's range).
///
/// # Errors
/// The system's refusal, with what to do about it.
pub fn make_current_thread_fifo(priority: u8) -> Result<(), String> {
    #[cfg(unix)]
    {
        use thread_priority::unix::{
            RealtimeThreadSchedulePolicy, ThreadSchedulePolicy, set_thread_priority_and_policy, thread_native_id,
        };
        use thread_priority::{ThreadPriority, ThreadPriorityValue};
        let value = ThreadPriorityValue::try_from(priority).map_err(|e| format!("priority {priority}: {e}"))?;
        set_thread_priority_and_policy(
            thread_native_id(),
            ThreadPriority::Crossplatform(value),
            ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
        )
        .map_err(|e| {
            format!(
                "SCHED_FIFO priority {priority} for the RSI streamer thread ({e:?}): run with CAP_SYS_NICE (as \
                 root, or `setcap cap_sys_nice+ep` on the binary) or raise the user's rtprio limit \
                 (/etc/security/limits.conf), or leave out --rt-priority"
            )
        })
    }
    #[cfg(not(unix))]
    {
        Err(format!("SCHED_FIFO priority {priority}: real-time scheduling is supported on Unix only"))
    }
}

/// Locks the process's memory, present and future, so a page fault cannot stall the streamer.
///
/// # Errors
/// The system's refusal, with what to do about it.
pub fn lock_memory() -> Result<(), String> {
    #[cfg(unix)]
    {
        use nix::sys::mman::{MlockAllFlags, mlockall};
        mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE).map_err(|e| {
            format!(
                "locking memory ({e}): run with CAP_IPC_LOCK or raise the user's memlock limit \
                 (ulimit -l, /etc/security/limits.conf), or leave out --lock-memory"
            )
        })
    }
    #[cfg(not(unix))]
    {
        Err("locking memory is supported on Unix only".into())
    }
}
