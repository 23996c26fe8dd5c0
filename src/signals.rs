//! A command stopped by SIGINT, SIGTERM or SIGHUP takes its temporary files with it: the
//! signals are blocked in every thread and waited for by one of their own, which removes
//! the writes under way and exits as the shell expects (128 + the signal).

/// Installs the waiting thread; call before any other thread is started (they inherit the
/// blocked signals). Child processes get an empty mask from `std::process::Command`.
pub fn remove_temporaries_on_termination() {
    // SAFETY: the set is initialised by sigemptyset before use; pthread_sigmask and sigwait
    // only read it.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            libc::sigaddset(&mut set, signal);
        }
        if libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) != 0 {
            return;
        }
        std::thread::spawn(move || {
            let mut signal = 0;
            if libc::sigwait(&set, &mut signal) == 0 {
                crate::io::atomic::remove_temporaries();
                eprintln!("error: stopped by signal {signal}; the files under way were removed, those written before are complete");
                std::process::exit(128 + signal);
            }
        });
    }
}
