#include "core/cluster.h"

#include <algorithm>
#include <atomic>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <utility>

#ifdef FSDVLN_HAVE_MPI
#include <mpi.h>
#endif

namespace fsd::cluster {

namespace {

int gRank = 0, gSize = 1;
std::atomic<unsigned long long> gBytes{0};

// MPI counts are ints: large messages go in pieces of this many elements.
constexpr std::size_t kPiece = std::size_t(1) << 30;

#ifdef FSDVLN_HAVE_MPI
bool gInitialised = false;

bool launched() {
  // Set by OpenMPI's mpirun (the first two), by PMI launchers such as Slurm's srun --mpi=pmi2.
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"}) {
    if (std::getenv(name)) return true;
  }
  return false;
}

void check(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw Error(std::string("MPI: ") + what + " failed: " + std::string(text, std::size_t(length)));
}

void sendBytes(const char* data, std::size_t n, int to) {
  for (std::size_t at = 0; at < n || (n == 0 && at == 0); at += kPiece) {
    const int piece = static_cast<int>(std::min(kPiece, n - at));
    check(MPI_Send(data + at, piece, MPI_CHAR, to, 0, MPI_COMM_WORLD), "MPI_Send");
    if (n == 0) break;
  }
}

void receiveBytes(char* data, std::size_t n, int from) {
  for (std::size_t at = 0; at < n || (n == 0 && at == 0); at += kPiece) {
    const int piece = static_cast<int>(std::min(kPiece, n - at));
    check(MPI_Recv(data + at, piece, MPI_CHAR, from, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
          "MPI_Recv");
    if (n == 0) break;
  }
}

template <typename T>
void reduce(T* data, std::size_t n, MPI_Datatype type) {
  for (std::size_t at = 0; at < n; at += kPiece) {
    const int piece = static_cast<int>(std::min(kPiece, n - at));
    check(MPI_Allreduce(MPI_IN_PLACE, data + at, piece, type, MPI_SUM, MPI_COMM_WORLD),
          "MPI_Allreduce");
  }
  gBytes += n * sizeof(T);
}
#endif

}  // namespace

bool builtIn() {
#ifdef FSDVLN_HAVE_MPI
  return true;
#else
  return false;
#endif
}

void init(int* argc, char*** argv) {
#ifdef FSDVLN_HAVE_MPI
  if (gInitialised || !launched()) return;
  // A rank waiting in a collective yields its core instead of spinning on it (OpenMPI's default
  // is to poll at full speed): ranks share cores with their own worker threads, and with each
  // other when oversubscribed. A value the user set is kept.
  setenv("OMPI_MCA_mpi_yield_when_idle", "1", 0);
  int provided = 0;
  // Only the main thread calls MPI; worker threads never do.
  if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) return;
  gInitialised = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &gRank);
  MPI_Comm_size(MPI_COMM_WORLD, &gSize);
  // Errors come back as codes (check() turns them into fsd::Error) instead of aborting inside
  // MPI with its own words.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
#else
  (void)argc;
  (void)argv;
#endif
}

Launch launchedWithoutMpi() {
  Launch l;
#ifndef FSDVLN_HAVE_MPI
  auto number = [](const char* a, const char* b) {
    const char* v = std::getenv(a);
    if (!v) v = std::getenv(b);
    return v ? std::atoi(v) : 0;
  };
  l.ranks = number("OMPI_COMM_WORLD_SIZE", "PMI_SIZE");
  l.rank = number("OMPI_COMM_WORLD_RANK", "PMI_RANK");
  if (l.ranks < 2) l = Launch{};
#endif
  return l;
}

void finalize() {
#ifdef FSDVLN_HAVE_MPI
  if (gInitialised) MPI_Finalize();
  gInitialised = false;
#endif
}

void abortAll(int code) {
#ifdef FSDVLN_HAVE_MPI
  if (gInitialised && gSize > 1) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

int rank() {
  return gRank;
}
int size() {
  return gSize;
}
bool distributed() {
  return gSize > 1;
}

std::string rankName(int r) {
  return "rank " + std::to_string(r) + " of " + std::to_string(gSize);
}

std::vector<std::string> gather(const std::string& mine) {
  if (gSize == 1) return {mine};
#ifdef FSDVLN_HAVE_MPI
  // Point to point in rank order: no int limit on a rank's share, and rank 0 holds one
  // message at a time beside what it has.
  std::uint64_t n = mine.size();
  if (gRank != 0) {
    check(MPI_Send(&n, 1, MPI_UINT64_T, 0, 1, MPI_COMM_WORLD), "MPI_Send");
    sendBytes(mine.data(), mine.size(), 0);
    return {};
  }
  std::vector<std::string> all(static_cast<std::size_t>(gSize));
  all[0] = mine;
  for (int r = 1; r < gSize; ++r) {
    check(MPI_Recv(&n, 1, MPI_UINT64_T, r, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    std::string& s = all[static_cast<std::size_t>(r)];
    s.resize(n);
    receiveBytes(s.data(), s.size(), r);
  }
  return all;
#else
  return {mine};
#endif
}

std::string broadcast(const std::string& fromRoot) {
  if (gSize == 1) return fromRoot;
#ifdef FSDVLN_HAVE_MPI
  std::uint64_t n = fromRoot.size();
  check(MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD), "MPI_Bcast");
  std::string s = gRank == 0 ? fromRoot : std::string(n, '\0');
  for (std::size_t at = 0; at < n; at += kPiece) {
    const int piece = static_cast<int>(std::min<std::size_t>(kPiece, n - at));
    check(MPI_Bcast(s.data() + at, piece, MPI_CHAR, 0, MPI_COMM_WORLD), "MPI_Bcast");
  }
  return s;
#else
  return fromRoot;
#endif
}

void allReduceSum(float* data, std::size_t n) {
  if (gSize == 1) return;
#ifdef FSDVLN_HAVE_MPI
  reduce(data, n, MPI_FLOAT);
#else
  (void)data;
  (void)n;
#endif
}

void allReduceSum(double* data, std::size_t n) {
  if (gSize == 1) return;
#ifdef FSDVLN_HAVE_MPI
  reduce(data, n, MPI_DOUBLE);
#else
  (void)data;
  (void)n;
#endif
}

PendingSum::~PendingSum() {
  try {
    wait();
  } catch (...) {
    // A destructor must not throw; the error was MPI's, and the job ends with it elsewhere.
  }
}

PendingSum::PendingSum(PendingSum&& other) noexcept
    : request_(std::exchange(other.request_, nullptr)) {}

PendingSum& PendingSum::operator=(PendingSum&& other) noexcept {
  if (this != &other) {
    try {
      wait();
    } catch (...) {
    }
    request_ = std::exchange(other.request_, nullptr);
  }
  return *this;
}

void PendingSum::wait() {
#ifdef FSDVLN_HAVE_MPI
  if (!request_) return;
  auto* request = static_cast<MPI_Request*>(request_);
  request_ = nullptr;
  const int code = MPI_Wait(request, MPI_STATUS_IGNORE);
  delete request;
  check(code, "MPI_Wait");
#endif
}

PendingSum startSum(float* data, std::size_t n) {
  PendingSum pending;
  if (gSize == 1 || n == 0) return pending;
#ifdef FSDVLN_HAVE_MPI
  if (n > kPiece) {
    // One request per sum: a vector this large is summed at once.
    allReduceSum(data, n);
    return pending;
  }
  auto* request = new MPI_Request;
  const int code = MPI_Iallreduce(MPI_IN_PLACE, data, static_cast<int>(n), MPI_FLOAT, MPI_SUM,
                                  MPI_COMM_WORLD, request);
  if (code != MPI_SUCCESS) {
    delete request;
    check(code, "MPI_Iallreduce");
  }
  pending.request_ = request;
  gBytes += n * sizeof(float);
#else
  (void)data;
#endif
  return pending;
}

unsigned long long bytesReduced() {
  return gBytes;
}

Failure failureOf(std::exception_ptr error, long long order) {
  Failure f;
  f.order = order;
  try {
    if (error) std::rethrow_exception(error);
    f.message = "unknown error";
  } catch (const std::exception& e) {
    f.message = e.what();
  } catch (...) {
    f.message = "unknown error";
  }
  return f;
}

void agree(const std::optional<Failure>& mine) {
  if (gSize == 1) {
    if (mine) throw AgreedError(mine->message);
    return;
  }
  // "" for none; else the order, a space, the message.
  const std::string status = mine ? std::to_string(mine->order) + " " + mine->message : "";
  std::string verdict;
  const std::vector<std::string> all = gather(status);
  if (gRank == 0) {
    long long best = LLONG_MAX;
    for (int r = 0; r < gSize; ++r) {
      const std::string& s = all[static_cast<std::size_t>(r)];
      if (s.empty()) continue;
      const std::size_t space = s.find(' ');
      const long long order = std::stoll(s.substr(0, space));
      if (verdict.empty() || order < best) {
        best = order;
        verdict = rankName(r) + ": " + s.substr(space + 1);
      }
    }
  }
  verdict = broadcast(verdict);
  if (!verdict.empty()) throw AgreedError(verdict);
}

void agree(std::exception_ptr error, long long order) {
  if (gSize == 1) {
    if (error) std::rethrow_exception(error);
    return;
  }
  agree(error ? std::optional<Failure>(failureOf(error, order)) : std::nullopt);
}

std::vector<std::string> clusterEpisodes(const std::vector<long long>& jobs,
                                         const ParallelOptions& options,
                                         const std::function<std::string(int, long long)>& run,
                                         const std::function<std::string(long long)>& name,
                                         const std::function<int(std::size_t)>& owner,
                                         WorkerPool* pool) {
  std::vector<std::size_t> mine;
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const int r = owner ? owner(k) : static_cast<int>(k % static_cast<std::size_t>(gSize));
    if (r < 0 || r >= gSize) throw std::logic_error("clusterEpisodes: an owner outside the ranks");
    if (r == gRank) mine.push_back(k);
  }
  std::vector<std::string> results(mine.size());
  auto pooled = [&](const std::function<void(int, long long)>& fn) {
    if (pool) {
      pool->run(static_cast<long long>(mine.size()), options, fn);
    } else {
      parallelEpisodes(static_cast<long long>(mine.size()), options, fn);
    }
  };
  if (gSize == 1) {
    pooled([&](int worker, long long j) {
      results[std::size_t(j)] = run(worker, jobs[mine[std::size_t(j)]]);
    });
    return results;
  }
  std::optional<Failure> failure;
  try {
    pooled([&](int worker, long long j) {
      const long long index = jobs[mine[std::size_t(j)]];
      try {
        results[std::size_t(j)] = run(worker, index);
      } catch (...) {
        Failure f = failureOf(std::current_exception(), index);
        const std::string who = name ? name(index) : "job " + std::to_string(index);
        if (!who.empty()) f.message = who + ": " + f.message;
        throw Error(std::to_string(index) + " " + f.message);
      }
    });
  } catch (const Error& e) {
    // The pool rethrew the lowest failing job of this rank, its index in front.
    const std::string text = e.what();
    const std::size_t space = text.find(' ');
    failure = Failure{std::stoll(text.substr(0, space)), text.substr(space + 1)};
  }
  agree(failure);
  // Results travel as length-prefixed records, the rank's jobs in their order.
  std::string packed;
  for (const std::string& r : results) {
    const std::uint64_t n = r.size();
    packed.append(reinterpret_cast<const char*>(&n), sizeof n);
    packed += r;
  }
  const std::vector<std::string> all = gather(packed);
  if (gRank != 0) return {};
  std::vector<std::string> out(jobs.size());
  std::vector<std::size_t> at(static_cast<std::size_t>(gSize), 0);
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const int r = owner ? owner(k) : static_cast<int>(k % static_cast<std::size_t>(gSize));
    const std::string& p = all[static_cast<std::size_t>(r)];
    std::size_t& pos = at[static_cast<std::size_t>(r)];
    std::uint64_t n = 0;
    std::memcpy(&n, p.data() + pos, sizeof n);
    pos += sizeof n;
    out[k] = p.substr(pos, n);
    pos += n;
  }
  return out;
}

std::vector<long long> shareOf(long long count, int rank, int ranks) {
  std::vector<long long> mine;
  if (ranks < 1 || rank < 0 || rank >= ranks) return mine;
  for (long long i = rank; i < count; i += ranks) mine.push_back(i);
  return mine;
}

Shard parseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  auto number = [&](const std::string& s, long long& out) {
    if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos)
      return false;
    out = std::stoll(s);
    return true;
  };
  long long i = -1, n = -1;
  if (slash == std::string::npos || !number(text.substr(0, slash), i) ||
      !number(text.substr(slash + 1), n) || n < 1 || i >= n) {
    throw Error("--shard: expected I/N with 0 <= I < N (shard I of N, counted from 0), got '" +
                printable(text, 60) + "'");
  }
  return {static_cast<int>(i), static_cast<int>(n)};
}

std::string shardText(const Shard& s) {
  return std::to_string(s.index) + "/" + std::to_string(s.count);
}

}  // namespace fsd::cluster
