//! Every message as it could arrive through shared memory, any bit pattern: validation accepts
//! or refuses it, never panics. The payloads are plain data (`#[repr(C)]`, numbers only), so every
//! bit pattern is a value of the type.
#![no_main]
use libfuzzer_sys::fuzz_target;
use shared_types::messages::*;
use shared_types::validate::*;

/// The first `size_of::<T>()` bytes as a `T` (zero-padded).
fn read<T: Copy + Default>(bytes: &[u8]) -> T {
    let mut value = T::default();
    let n = bytes.len().min(std::mem::size_of::<T>());
    // SAFETY: T is a plain-data message (numbers and arrays of numbers only), valid for every
    // bit pattern; at most size_of::<T>() bytes are written into it.
    unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), &mut value as *mut T as *mut u8, n) };
    value
}

fuzz_target!(|bytes: &[u8]| {
    let Some((&kind, rest)) = bytes.split_first() else {
        return;
    };
    match kind % 8 {
        0 => drop(read::<Goal>(rest).validate()),
        1 => drop(read::<Odometry>(rest).validate()),
        2 => drop(read::<CmdVel>(rest).validate()),
        3 => drop(read::<Status>(rest).validate()),
        4 => drop(read::<SimTruth>(rest).validate()),
        5 => {
            let header = read::<GridHeader>(rest);
            let cells: Vec<i8> = rest
                .iter()
                .skip(size_of::<GridHeader>())
                .map(|&b| b as i8)
                .collect();
            drop(validate_grid(&header, &cells));
        }
        6 => {
            let header = read::<ScanHeader>(rest);
            let ranges: Vec<f32> = rest
                .get(size_of::<ScanHeader>()..)
                .unwrap_or(&[])
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            drop(validate_scan(&header, &ranges));
        }
        _ => {
            let header = read::<PlanHeader>(rest);
            let poses: Vec<Pose2D> = rest
                .get(size_of::<PlanHeader>()..)
                .unwrap_or(&[])
                .chunks(size_of::<Pose2D>())
                .map(read::<Pose2D>)
                .collect();
            drop(validate_plan(&header, &poses));
        }
    }
});
