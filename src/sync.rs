//! Threading helpers every layer shares: a lock that survives poisoning, the text of a caught
//! panic, and the one marker of a cancelled computation.

use std::any::Any;
use std::sync::{Mutex, MutexGuard, PoisonError};

/// Locks `m`, taking the guard even when the lock is poisoned. Every mutex in coopnav guards
/// data that is written whole (a memo entry, a pushed result), so a panic on another thread
/// while it held the lock leaves that data usable.
pub fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The text of a caught panic payload, or "unknown panic" when it is neither `&str` nor
/// `String`.
pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// A computation stopped before it finished because its cancel flag was set: the unwind
/// payload of a cancelled analysis, and the error of a cancelled Monte Carlo validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("cancelled before it finished")]
pub struct Cancelled;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panic_messages_of_both_string_kinds() {
        let a = std::panic::catch_unwind(|| panic!("static text")).unwrap_err();
        assert_eq!(panic_message(a.as_ref()), "static text");
        let n = 3;
        let b = std::panic::catch_unwind(|| panic!("formatted {n}")).unwrap_err();
        assert_eq!(panic_message(b.as_ref()), "formatted 3");
        let c: Box<dyn Any + Send> = Box::new(7_u8);
        assert_eq!(panic_message(c.as_ref()), "unknown panic");
    }

    #[test]
    fn a_poisoned_lock_still_gives_its_data() {
        let m = std::sync::Arc::new(Mutex::new(5));
        let m2 = m.clone();
        let _ = std::thread::spawn(move || {
            let _g = m2.lock().unwrap();
            panic!("poison it");
        })
        .join();
        assert!(m.is_poisoned());
        assert_eq!(*lock(&m), 5);
    }
}
