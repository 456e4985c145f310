#pragma once
// The program under MPI (built with DFMRAC_MPI; docs/cluster.md). Started by mpirun or srun, the
// program runs on every rank; rank 0 reads the inputs, writes every output and prints; the other
// ranks read the same inputs (checked by fingerprint), compute the chunks rank 0 hands them and
// print nothing.
//
// The protocol between rank 0 and a worker rank w, for one command:
//   w -> 0  HELLO(fingerprint)  when w enters the run (or serve), or FAIL(code, message) if w cannot
//   0 -> w  WORK(first, n, request)  at most three chunks outstanding per worker, one more per
//                               RESULT; a request's bytes (empty for run()) travel with its chunks
//   w -> 0  RESULT(first, items)
//   w -> 0  FAIL(code, message) if w fails inside a chunk (it then waits for STOP)
//   0 -> w  STOP                once rank 0 is done (success or not), after every outstanding
//                               RESULT and each worker's HELLO or FAIL has arrived
// so no message is left unmatched and no rank waits for one that never comes. A command is one
// run() (study, batch, margin) or many requests (tune: one per evaluation or set of starts), all
// between the one HELLO and the one STOP. Rank 0 computes chunks itself between messages. A killed rank ends the whole
// job (mpirun's default); rows that rank 0 had written stay in the .partial stream, which resumes.
#include <map>
#include <string>
#include <vector>

#include "dfmrac/executor.hpp"

namespace dfmrac::cli {

class MpiExecutor final : public Executor {
 public:
  /// Initialises MPI when the program was started by an MPI launcher (Open MPI's mpirun, or a
  /// PMI/PMIx launcher such as srun); otherwise does nothing and size() is 1.
  MpiExecutor(int& argc, char**& argv);
  /// Finalises MPI; on rank 0 first calls finish() if it was not called.
  ~MpiExecutor() override;
  MpiExecutor(const MpiExecutor&) = delete;
  MpiExecutor& operator=(const MpiExecutor&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }

  bool writer() const override { return rank_ == 0; }
  int processes() const override { return size_; }
  long run(const std::string& inputs, long begin, long end, long chunk, const Item& item,
           const Emit& emit) const override;
  long request(const std::string& inputs, const std::string& request, long n, long chunk, const RequestItem& item,
               const Emit& emit) const override;
  void serve(const std::string& inputs, const RequestItem& item) const override;

  /// A collective that every rank calls once it has parsed its command line, before anything
  /// else talks to another rank: `code` is 0 if it parsed, else the exit code its `message` maps
  /// to. Returns "" when every rank parsed its command line and runs the same `command`; otherwise
  /// the one line to print (the first rank that failed, with its message, or that runs another
  /// command than rank 0), and sets `code` to the non-zero exit code every rank then returns. So no
  /// rank waits for a rank that left. (Different inputs are found later, by their fingerprints.)
  std::string agree(const std::string& command, int& code, const std::string& message);

  /// Called on every rank once the command is known to be one that is spread (study, batch,
  /// margin, tune): from then on rank 0's finish() waits for every worker.
  void distribute() { distributed_ = true; }
  /// On a worker whose command failed before run(): tells rank 0 (code: the exit code the failure
  /// maps to) and waits for STOP.
  void fail(int code, const std::string& message);
  /// On rank 0, when the command is over (either way): waits for each worker's HELLO or FAIL and
  /// sends STOP. On a worker: nothing.
  void finish();

 private:
  struct Peer {
    bool heard = false;   // its HELLO or FAIL arrived
    bool ready = false;   // its HELLO matched rank 0's inputs
    int outstanding = 0;  // chunks handed out, not yet returned
  };
  // `requests`: one of many requests (every worker is heard before the first chunk, and the ready
  // ones get theirs first); otherwise the command's one run() (every worker heard by the end).
  long run_writer(const std::string& inputs, const std::string& request, long begin, long end, long chunk,
                  const RequestItem& item, const Emit& emit, bool requests) const;
  void wait_for_stop() const;
  class WriterRound;  // one run_writer call (mpi_executor.cpp)

  int rank_ = 0, size_ = 1;
  bool initialised_ = false, distributed_ = false, finished_ = false;
  mutable std::vector<Peer> peers_;
  mutable std::string failure_;  // the first worker failure rank 0 heard of
  mutable int failure_code_ = 0;
};

}  // namespace dfmrac::cli
