// Heap settings for one short `quell` run (a job in, a result out, exit).
#pragma once

namespace quell::cli {

/// Keeps freed memory in the heap and backs the heap with transparent huge pages where the
/// kernel offers them (THP "madvise" mode, Debian's default). Call once, first thing in main.
void tune_heap_for_short_run();

}  // namespace quell::cli
