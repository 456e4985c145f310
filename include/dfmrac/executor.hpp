#pragma once
// Where the independent items of a study, batch or margin run are computed. An item is one grid
// point (a CSV row), one batch run (its files and table rows) or one margin bisection, and the
// result of item i depends on i alone, so it does not matter which thread or process computes it.
//
// The library's Executor computes the items in this process on its OpenMP threads. The program
// built with MPI (DFMRAC_MPI) passes its own (apps/cli/mpi_executor.hpp): rank 0, the writer,
// hands out chunks of items to the other ranks, computes chunks itself in between, and emits the
// items in index order; the other ranks only compute (docs/cluster.md). Either way the writer
// sees the same items in the same order, so the outputs are the same bytes.
//
// A study, batch or margin run is one run() over items known in advance. A tuning run cannot know
// its points in advance (the optimiser makes them), so it makes many requests: each request's
// bytes (the points to evaluate, or the starts and the replayed history) travel with its chunks,
// and the item is computed from them. The writer calls request(); every other process calls
// serve() and computes what the writer's requests hand it until the command ends.
#include <functional>
#include <string>
#include <vector>

namespace dfmrac {

class Executor {
 public:
  /// Computes item i; called from several threads at once. Returns "" only when the run was
  /// interrupted (interrupt.hpp) before the item was computed.
  using Item = std::function<std::string(long i)>;
  /// Receives finished items [first, first + items.size()) in index order, on the writer only.
  using Emit = std::function<void(long first, std::vector<std::string>& items)>;
  /// Computes item i of the request whose bytes are `request`; called from several threads at once.
  using RequestItem = std::function<std::string(const std::string& request, long i)>;

  virtual ~Executor() = default;

  /// True on the process that reads the inputs and writes the outputs (the local executor's one
  /// process; MPI's rank 0). A function given a non-writer executor writes nothing: it checks its
  /// inputs and calls run(), which then computes what the writer hands out.
  virtual bool writer() const { return true; }

  /// Items [begin, end) in chunks of `chunk` (>= 1). Every finished item reaches `emit` exactly
  /// once, in index order, until the first item that was not computed (an interrupt): returns how
  /// many were emitted. `inputs` is the run's fingerprint (fingerprint.hpp): a process that read
  /// other inputs than the writer is refused.
  virtual long run(const std::string& inputs, long begin, long end, long chunk, const Item& item,
                   const Emit& emit) const;

  /// How many processes compute items: 1 here, the number of ranks under MPI.
  virtual int processes() const { return 1; }

  /// On the writer, one of many requests of a command: items [0, n) of `request`, in chunks of at
  /// most `chunk`, emitted in index order as run() emits them; returns how many were emitted (an
  /// item that returns "" ends the request there). A worker's failure is thrown here, as in run().
  virtual long request(const std::string& inputs, const std::string& request, long n, long chunk,
                       const RequestItem& item, const Emit& emit) const;
  /// On every process but the writer: computes the items of the writer's requests until the
  /// command ends. Here, with no other process, it returns at once.
  virtual void serve(const std::string& /*inputs*/, const RequestItem& /*item*/) const {}
};

/// The one-process executor (what every library function uses unless given another).
const Executor& local_executor();

/// An item made of several strings, and back: each string's length (8 bytes), then the bytes.
/// unpack_strings throws std::invalid_argument on bytes that pack_strings did not make.
std::string pack_strings(const std::vector<std::string>& parts);
std::vector<std::string> unpack_strings(const std::string& bytes);

/// Items [first, first + n) on this process's OpenMP threads (dynamic schedule, one item at a time).
std::vector<std::string> compute_chunk(long first, long n, const Executor::Item& item);

}  // namespace dfmrac
