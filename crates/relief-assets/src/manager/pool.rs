//! The loader threads: a fixed pool taking jobs from one queue.

use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread;

use super::lock;

/// One load, with its slot and the progress counter bound.
pub(super) type Job = Box<dyn FnOnce() + Send>;

/// Starts `threads` loader threads and returns the queue they take jobs from; they stop once every
/// sender is dropped and the queue is empty. Fails only when the OS refuses to start a thread.
pub(super) fn start(threads: usize) -> std::io::Result<Sender<Job>> {
    let (sender, receiver) = mpsc::channel::<Job>();
    let receiver = Arc::new(Mutex::new(receiver));
    for index in 0..threads {
        let receiver = Arc::clone(&receiver);
        thread::Builder::new().name(format!("relief-loader-{index}")).spawn(move || loader_thread(&receiver))?;
    }
    Ok(sender)
}

fn loader_thread(receiver: &Mutex<Receiver<Job>>) {
    loop {
        // The lock is held only while waiting for a job, not while running it, so threads load in
        // parallel and take turns at the queue.
        let job = lock(receiver).recv();
        match job {
            Ok(job) => job(),
            Err(mpsc::RecvError) => return,
        }
    }
}
