#include "mpi_executor.hpp"

#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "dfmrac/core/interrupt.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/output/fingerprint.hpp"

namespace dfmrac::cli {
namespace {

enum Tag : int { kHello = 1, kFail, kWork, kResult, kStop };
constexpr int kDepth = 3;  // chunks outstanding per worker: one computing, two queued

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

void send(int dest, int tag, const std::string& bytes) {
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD);
}

// The message `st` announced (by MPI_Probe or MPI_Iprobe), received whole.
std::string receive(const MPI_Status& st) {
  int count = 0;
  MPI_Get_count(&st, MPI_BYTE, &count);
  std::string bytes(static_cast<std::size_t>(count), '\0');
  MPI_Recv(bytes.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return bytes;
}

// RESULT: the first item's index, then the items; WORK: the first index and the count.
std::string pack(long first, std::vector<std::string> items) {
  items.insert(items.begin(), std::to_string(first));
  return pack_strings(items);
}
long unpack(const std::string& bytes, std::vector<std::string>& items) {
  items = unpack_strings(bytes);
  const long first = std::stol(items.at(0));
  items.erase(items.begin());
  return first;
}

std::string fail_message(int code, const std::string& message) { return std::to_string(code) + " " + message; }

}  // namespace

MpiExecutor::MpiExecutor(int& argc, char**& argv) {
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);  // only the main thread calls MPI
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  peers_.resize(static_cast<std::size_t>(size_));
}

MpiExecutor::~MpiExecutor() {
  if (!initialised_) return;
  finish();
  MPI_Finalize();
}

std::string MpiExecutor::agree(const std::string& command, int& code, const std::string& message) {
  if (!initialised_ || size_ == 1) return code == 0 ? "" : message;
  constexpr int kText = 240;  // a message's first characters, gathered to rank 0
  const std::uint64_t hash = dfmrac::fnv1a64(command);
  std::vector<int> codes(static_cast<std::size_t>(size_));
  std::vector<std::uint64_t> hashes(static_cast<std::size_t>(size_));
  MPI_Allgather(&code, 1, MPI_INT, codes.data(), 1, MPI_INT, MPI_COMM_WORLD);
  MPI_Allgather(&hash, 1, MPI_UINT64_T, hashes.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD);
  char mine[kText] = {};
  std::snprintf(mine, sizeof mine, "%s", one_line(message).c_str());
  std::vector<char> texts(rank_ == 0 ? static_cast<std::size_t>(size_) * kText : 0);
  MPI_Gather(mine, kText, MPI_CHAR, texts.data(), kText, MPI_CHAR, 0, MPI_COMM_WORLD);
  for (int r = 0; r < size_; ++r) {
    const auto k = static_cast<std::size_t>(r);
    if (codes[k] != 0) {
      code = codes[k];
      return rank_ != 0 ? "failed"
             : r == 0   ? message
                        : "rank " + std::to_string(r) + ": " + std::string(&texts[k * kText]);
    }
  }
  for (int r = 1; r < size_; ++r)
    if (hashes[static_cast<std::size_t>(r)] != hashes[0]) {
      code = 2;
      return "rank " + std::to_string(r) + " runs another command than rank 0: every rank must run the same command";
    }
  return "";
}

void MpiExecutor::fail(int code, const std::string& message) {
  if (rank_ == 0 || size_ == 1 || !distributed_) return;
  send(0, kFail, fail_message(code, "rank " + std::to_string(rank_) + ": " + one_line(message)));
  wait_for_stop();
}

void MpiExecutor::wait_for_stop() const {
  MPI_Status st;
  while (true) {
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    receive(st);  // WORK handed out before rank 0 heard of a failure is dropped
    if (st.MPI_TAG == kStop) return;
  }
}

void MpiExecutor::finish() {
  if (rank_ != 0 || size_ == 1 || !distributed_ || finished_) return;
  finished_ = true;
  MPI_Status st;
  for (int w = 1; w < size_; ++w) {
    Peer& p = peers_[static_cast<std::size_t>(w)];
    while (!p.heard || p.outstanding > 0) {
      MPI_Probe(w, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
      receive(st);
      if (st.MPI_TAG == kHello || st.MPI_TAG == kFail) p.heard = true;
      if (st.MPI_TAG == kResult) --p.outstanding;
      if (st.MPI_TAG == kFail) p.outstanding = 0;
    }
    send(w, kStop, "");
  }
}

long MpiExecutor::run(const std::string& inputs, long begin, long end, long chunk, const Item& item,
                      const Emit& emit) const {
  if (size_ == 1) return Executor::run(inputs, begin, end, chunk, item, emit);
  const RequestItem by_index = [&item](const std::string&, long i) { return item(i); };
  if (rank_ != 0) {
    serve(inputs, by_index);
    return 0;
  }
  return run_writer(inputs, "", begin, end, chunk, by_index, emit, false);
}

long MpiExecutor::request(const std::string& inputs, const std::string& request, long n, long chunk,
                          const RequestItem& item, const Emit& emit) const {
  if (size_ == 1) return Executor::request(inputs, request, n, chunk, item, emit);
  if (rank_ != 0) throw std::logic_error("MpiExecutor::request: only rank 0 makes requests; the others serve");
  return run_writer(inputs, request, 0, n, chunk, item, emit, true);
}

void MpiExecutor::serve(const std::string& inputs, const RequestItem& item) const {
  if (size_ == 1 || rank_ == 0) return;
  send(0, kHello, inputs);
  MPI_Request pending = MPI_REQUEST_NULL;
  std::string sending;  // the bytes of `pending`, kept alive until it completes
  MPI_Status st;
  while (true) {
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    const std::string msg = receive(st);
    if (st.MPI_TAG == kStop) break;
    std::vector<std::string> work;
    const long first = unpack(msg, work), n = std::stol(work.at(0));
    const std::string& req = work.at(1);
    std::string result;
    try {
      result = pack(first, compute_chunk(first, n, [&](long i) { return item(req, i); }));
    } catch (const std::exception& e) {
      MPI_Wait(&pending, MPI_STATUS_IGNORE);
      send(0, kFail,
           fail_message(1, "rank " + std::to_string(rank_) + " failed at items " + std::to_string(first) + ".." +
                               std::to_string(first + n - 1) + ": " + one_line(e.what())));
      wait_for_stop();
      return;
    }
    MPI_Wait(&pending, MPI_STATUS_IGNORE);
    sending = std::move(result);
    MPI_Isend(sending.data(), static_cast<int>(sending.size()), MPI_BYTE, 0, kResult, MPI_COMM_WORLD, &pending);
  }
  MPI_Wait(&pending, MPI_STATUS_IGNORE);
}

// One run() or request() on rank 0: hands chunks to the workers, computes its own between their
// messages, and emits the finished items in order (the protocol at the top of mpi_executor.hpp).
class MpiExecutor::WriterRound {
 public:
  WriterRound(const MpiExecutor& ex, const std::string& inputs, const std::string& request, long begin, long end,
              long chunk, const RequestItem& item, const Emit& emit, bool requests)
      : ex_(ex),
        request_(request),
        end_(end),
        chunk_(chunk),
        item_(item),
        emit_(emit),
        requests_(requests),
        next_(begin),
        emitted_(begin),
        stopping_(!ex.failure_.empty()),
        min_chunk_(std::min<long>(chunk, omp_get_max_threads())) {
    Fingerprint::parse(inputs, ours_);
  }

  /// Runs the round; returns the last item emitted + 1.
  long run() {
    MPI_Status st;
    if (requests_) {
      // Every worker is heard before the first chunk (each sends HELLO or FAIL as it enters serve),
      // so that a request of a few long items is shared from the start; the workers heard at an
      // earlier request get their chunks first.
      hear_every_worker();
      for (int w = 1; w < ex_.size_; ++w)
        if (peer(w).ready)
          for (int k = 0; k < kDepth; ++k) hand_out(w);
    }
    while (true) {
      int flag = 0;
      while (MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), flag) handle(st);
      // A request is short (one evaluation, or starts that watch the interrupt themselves): it is
      // always completed, and the caller stops after it.
      if (!requests_ && interrupted()) stopping_ = true;
      if (!stopping_ && next_ < end_) {
        // Rank 0's own chunks are the smallest (one item per thread), so that it answers the
        // workers' messages within about one item's time.
        const long first = next_, n = std::min(end_ - next_, min_chunk_);
        next_ += n;
        done_[first] = compute_chunk(first, n, [&](long i) { return item_(request_, i); });
      } else if (outstanding_ > 0) {
        MPI_Probe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
        handle(st);
      } else {
        break;
      }
      flush();
    }
    // Every worker has entered the run (HELLO) or failed (FAIL) before rank 0 reports: a worker
    // that could not read its inputs is named even when rank 0 and the others did all the work. (A
    // request heard them all before its first chunk.)
    hear_every_worker();
    flush();
    return emitted_;
  }

 private:
  Peer& peer(int w) const { return ex_.peers_[static_cast<std::size_t>(w)]; }

  void stop_with(int code, const std::string& why) {
    if (ex_.failure_.empty()) {
      ex_.failure_ = why;
      ex_.failure_code_ = code;
    }
    stopping_ = true;
  }

  // Guided chunks: at most `chunk`, shrinking with the work left so that the ranks finish
  // together, and no fewer items than a rank has threads unless that would leave a rank without
  // work (a few long items, such as a tuning run's starts, go one rank each).
  long next_size() const {
    const long size = ex_.size_, left = end_ - next_, share = (left + 2L * size - 1) / (2L * size);
    const long lower = std::min(min_chunk_, (left + size - 1) / size);
    return std::min(left, std::clamp(share, lower, chunk_));
  }

  // In a request (a few long items, such as tuning starts or a point's scenarios), a worker gets a
  // second and third chunk only while there are two more for every rank, so that the last items
  // are not queued behind a busy rank.
  void hand_out(int w) {
    Peer& p = peer(w);
    if (stopping_ || next_ >= end_ || p.outstanding >= kDepth) return;
    if (requests_ && p.outstanding > 0 && end_ - next_ < 2L * ex_.size_ * min_chunk_) return;
    const long n = next_size();
    send(w, kWork, pack(next_, {std::to_string(n), request_}));
    next_ += n;
    ++p.outstanding;
    ++outstanding_;
  }

  void handle(const MPI_Status& st) {
    const int w = st.MPI_SOURCE;
    Peer& p = peer(w);
    const std::string msg = receive(st);
    if (st.MPI_TAG == kHello) {
      p.heard = true;
      Fingerprint theirs;
      const std::string diff = Fingerprint::parse(msg, theirs) ? ours_.difference(theirs) : "its inputs";
      if (!diff.empty()) {
        stop_with(2, "rank " + std::to_string(w) + " read other inputs than rank 0 (" + diff +
                         "); every rank needs the same files");
        return;
      }
      p.ready = true;
      for (int k = 0; k < kDepth; ++k) hand_out(w);
    } else if (st.MPI_TAG == kResult) {
      std::vector<std::string> items;
      const long first = unpack(msg, items);
      done_[first] = std::move(items);
      --p.outstanding;
      --outstanding_;
      hand_out(w);
    } else if (st.MPI_TAG == kFail) {
      p.heard = true;
      outstanding_ -= p.outstanding;
      p.outstanding = 0;
      const std::size_t space = msg.find(' ');
      stop_with(std::atoi(msg.substr(0, space).c_str()), msg.substr(space + 1));
    }
  }

  // Emits the finished chunks that continue the emitted prefix, up to the first missing item.
  void flush() {
    while (!gap_ && !done_.empty() && done_.begin()->first == emitted_) {
      std::vector<std::string> items = std::move(done_.begin()->second);
      done_.erase(done_.begin());
      const auto hole = std::find(items.begin(), items.end(), std::string());
      gap_ = hole != items.end();
      items.erase(hole, items.end());
      emitted_ += static_cast<long>(items.size());
      if (!items.empty()) emit_(emitted_ - static_cast<long>(items.size()), items);
      if (gap_) stopping_ = true;
    }
  }

  // Waits for each worker's HELLO or FAIL.
  void hear_every_worker() {
    MPI_Status st;
    for (int w = 1; w < ex_.size_; ++w)
      while (!peer(w).heard) {
        MPI_Probe(w, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
        handle(st);
      }
  }

  const MpiExecutor& ex_;
  const std::string& request_;
  const long end_, chunk_;
  const RequestItem& item_;
  const Emit& emit_;
  const bool requests_;
  long next_, emitted_;
  bool stopping_, gap_ = false;
  int outstanding_ = 0;
  const long min_chunk_;
  std::map<long, std::vector<std::string>> done_;  // finished chunks not yet emitted, by first item
  Fingerprint ours_;
};

long MpiExecutor::run_writer(const std::string& inputs, const std::string& request, long begin, long end, long chunk,
                             const RequestItem& item, const Emit& emit, bool requests) const {
  const long emitted = WriterRound(*this, inputs, request, begin, end, chunk, item, emit, requests).run();
  if (!failure_.empty()) {
    if (failure_code_ == 2) throw InputError(failure_);
    throw std::runtime_error(failure_);
  }
  return emitted - begin;
}

}  // namespace dfmrac::cli
