//! In-process transport: serves ethercrab's `PduTx`/`PduRx` from a thread of its own,
//! running every frame through a shared [`Segment`].

use crate::Segment;
use ethercrab::{PduRx, PduTx};
use std::future::Future;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::task::{Context, Poll, Waker};
use std::thread::JoinHandle;

/// The running in-process transport; [`Transport::stop`] (or drop) ends its thread.
#[derive(Debug)]
pub struct Transport {
    segment: Arc<Mutex<Segment>>,
    stop: Arc<AtomicBool>,
    waker: Arc<Mutex<Option<Waker>>>,
    thread: Option<JoinHandle<()>>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

struct Serve {
    tx: PduTx<'static>,
    rx: PduRx<'static>,
    segment: Arc<Mutex<Segment>>,
    stop: Arc<AtomicBool>,
    waker: Arc<Mutex<Option<Waker>>>,
    buf: Vec<u8>,
}

impl Future for Serve {
    type Output = ();

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<()> {
        let this = self.get_mut();
        // Register the wakers before looking for frames, so no wake-up is lost.
        this.tx.replace_waker(cx.waker());
        *lock(&this.waker) = Some(cx.waker().clone());
        loop {
            if this.stop.load(Ordering::Acquire) || this.tx.should_exit() {
                return Poll::Ready(());
            }
            let Some(frame) = this.tx.next_sendable_frame() else {
                return Poll::Pending;
            };
            let buf = &mut this.buf;
            buf.clear();
            let sent = frame.send_blocking(|bytes| {
                buf.extend_from_slice(bytes);
                Ok(bytes.len())
            });
            if sent.is_err() {
                continue;
            }
            let answered = lock(&this.segment).process_frame(&mut this.buf);
            if answered {
                // A frame ethercrab has given up on (timed out) is refused; ignore that.
                let _ = this.rx.receive_frame(&this.buf);
            }
        }
    }
}

/// Starts serving `tx`/`rx` with `segment` on a new thread. Lost frames (fault injection)
/// are simply not answered: ethercrab times them out.
pub fn spawn_in_process(
    segment: Arc<Mutex<Segment>>,
    tx: PduTx<'static>,
    rx: PduRx<'static>,
) -> Transport {
    let stop = Arc::new(AtomicBool::new(false));
    let waker = Arc::new(Mutex::new(None));
    let serve = Serve {
        tx,
        rx,
        segment: segment.clone(),
        stop: stop.clone(),
        waker: waker.clone(),
        buf: Vec::with_capacity(1600),
    };
    let thread = std::thread::Builder::new()
        .name("ecemu-transport".into())
        .spawn(move || futures_lite::future::block_on(serve))
        .ok();
    Transport {
        segment,
        stop,
        waker,
        thread,
    }
}

impl Transport {
    /// The segment it serves.
    pub fn segment(&self) -> &Arc<Mutex<Segment>> {
        &self.segment
    }

    /// Locks the segment (to inject faults, read device state, advance the clock).
    pub fn lock(&self) -> MutexGuard<'_, Segment> {
        lock(&self.segment)
    }

    /// Whether the serving thread is running.
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Stops the thread and waits for it.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(w) = lock(&self.waker).take() {
            w.wake();
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Transport {
    fn drop(&mut self) {
        self.shutdown();
    }
}
