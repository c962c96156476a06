/// Dial's bucket queue for Dijkstra on voxel grids: items binned by distance in steps of
/// `width`. Order inside a bin is arbitrary; callers skip stale items (a label improved later
/// is pushed again), so results stay exact up to the bin width, and every grid step is longer
/// than a bin. O(1) push and pop, and no float ordering needed.
pub struct BucketQueue<T> {
    width: f32,
    buckets: Vec<Vec<(f32, T)>>,
    cursor: usize,
}

impl<T> BucketQueue<T> {
    pub fn new(width: f32) -> Self {
        Self { width, buckets: Vec::new(), cursor: 0 }
    }

    pub fn push(&mut self, d: f32, item: T) {
        let b = ((d / self.width) as usize).max(self.cursor);
        if b >= self.buckets.len() {
            self.buckets.resize_with(b + 1, Vec::new);
        }
        self.buckets[b].push((d, item));
    }

    pub fn pop(&mut self) -> Option<(f32, T)> {
        while self.cursor < self.buckets.len() {
            if let Some(item) = self.buckets[self.cursor].pop() {
                return Some(item);
            }
            self.cursor += 1;
        }
        None
    }
}
