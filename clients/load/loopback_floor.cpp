#include "loopback_floor.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <sched.h>
#include <sys/epoll.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "duration_report.hpp"

namespace stance::load {

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kReplyTimeoutMs = 5000;  // a round trip that takes this long means a broken echo

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

[[noreturn]] void fail(const char* what) {
  throw std::runtime_error(fmt::format("loopback floor: {}: {}", what, std::strerror(errno)));
}

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

int online_cpus() { return static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)); }

// A file descriptor closed when it goes.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }

 private:
  int fd_;
};

void pin_to(int core) {
  if (core < 0) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(core, &set);
  if (int err = pthread_setaffinity_np(pthread_self(), sizeof set, &set); err != 0) {
    errno = err;
    fail("pinning a thread to its CPU");
  }
}

void no_delay(int fd) {
  const int one = 1;
  if (setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one) != 0) fail("TCP_NODELAY");
}

void send_all(int fd, const std::vector<char>& bytes) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("send");
    }
    sent += static_cast<std::size_t>(n);
  }
}

// Blocks (sleeping in epoll_wait, or polling) until at least one byte is read. Returns false
// when the peer closed the connection; throws when nothing came within timeout_ms (-1: no limit).
bool read_some(int fd, int epoll_fd, bool poll, std::vector<char>& buffer, std::size_t& got,
               int timeout_ms) {
  const std::int64_t deadline =
      timeout_ms < 0 ? INT64_MAX : now_ns() + static_cast<std::int64_t>(timeout_ms) * 1'000'000;
  const auto timed_out = [timeout_ms] {
    return std::runtime_error(
        fmt::format("loopback floor: nothing to read within {} ms", timeout_ms));
  };
  for (;;) {
    const ssize_t n = ::recv(fd, buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (n > 0) {
      got = static_cast<std::size_t>(n);
      return true;
    }
    if (n == 0) return false;
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) fail("recv");
    if (poll) {
      if (now_ns() > deadline) throw timed_out();
      continue;
    }
    epoll_event event{};
    const int ready = epoll_wait(epoll_fd, &event, 1, timeout_ms);
    if (ready < 0 && errno != EINTR) fail("epoll_wait");
    if (ready == 0) throw timed_out();
  }
}

int epoll_for(int fd) {
  const int epoll_fd = epoll_create1(EPOLL_CLOEXEC);
  if (epoll_fd < 0) fail("epoll_create1");
  epoll_event event{};
  event.events = EPOLLIN;
  event.data.fd = fd;
  if (epoll_ctl(epoll_fd, EPOLL_CTL_ADD, fd, &event) != 0) {
    ::close(epoll_fd);
    fail("epoll_ctl");
  }
  return epoll_fd;
}

// The echo: answers every request_bytes read with reply_bytes, until the client closes. Runs in
// a child process (the server is another process than its client), with its buffers made before
// the fork.
void echo(const FloorConfig& c, int listener, const std::vector<char>& reply,
          std::vector<char>& buffer) {
  pin_to(c.echo_core);
  const Fd conn(::accept(listener, nullptr, nullptr));
  if (conn.get() < 0) fail("accept");
  ::close(listener);
  no_delay(conn.get());
  const Fd epoll_fd(epoll_for(conn.get()));
  std::size_t pending = 0;  // bytes of requests not answered yet
  for (;;) {
    std::size_t got = 0;
    // No timeout: the client's close ends the wait.
    if (!read_some(conn.get(), epoll_fd.get(), c.echo_poll, buffer, got, -1)) return;
    pending += got;
    for (; pending >= static_cast<std::size_t>(c.request_bytes);
         pending -= static_cast<std::size_t>(c.request_bytes)) {
      send_all(conn.get(), reply);
    }
  }
}

// Starts the echo in a child process that dies with its parent; returns its pid.
pid_t start_echo(const FloorConfig& c, int listener) {
  const std::vector<char> reply(static_cast<std::size_t>(c.reply_bytes), 'f');
  std::vector<char> buffer(64 * 1024);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) fail("fork");
  if (pid > 0) return pid;
  int status = 0;
  try {
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent) _exit(1);
    echo(c, listener, reply, buffer);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stance-loopback-floor: echo: %s\n", e.what());
    status = 1;
  }
  _exit(status);
}

// Waits for the echo to end (killing it first when `kill_it`); throws when it failed.
void finish_echo(pid_t pid, bool kill_it) {
  if (kill_it) ::kill(pid, SIGKILL);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) fail("waitpid");
  }
  if (!kill_it && !(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
    throw std::runtime_error(
        fmt::format("loopback floor: the echo process failed (status {})", status));
  }
}

}  // namespace

void validate(const FloorConfig& c) {
  require(c.rate > 0 && c.rate <= 10000, "--rate: must be > 0 and <= 10000");
  require(c.count >= 1 && c.count <= 10'000'000, "--count: must be 1..10000000");
  require(c.warmup >= 0 && c.warmup <= 1'000'000, "--warmup: must be 0..1000000");
  require(c.request_bytes >= 1 && c.request_bytes <= (1 << 20),
          "--request-bytes: must be 1..1048576");
  require(c.reply_bytes >= 1 && c.reply_bytes <= (1 << 20), "--reply-bytes: must be 1..1048576");
  require(c.spin_us >= 0 && c.spin_us <= 10000, "--spin-us: must be 0..10000");
  const int cpus = online_cpus();
  require(
      c.echo_core >= -1 && c.echo_core < cpus,
      fmt::format("--echo-core: no CPU {} on this machine (0..{}, or -1)", c.echo_core, cpus - 1));
  require(c.client_core >= -1 && c.client_core < cpus,
          fmt::format("--client-core: no CPU {} on this machine (0..{}, or -1)", c.client_core,
                      cpus - 1));
}

nlohmann::json run_floor(const FloorConfig& c) {
  validate(c);
  const Fd listener(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (listener.get() < 0) fail("socket");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;  // a free port
  socklen_t length = sizeof address;
  if (::bind(listener.get(), reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    fail("bind");
  }
  if (::listen(listener.get(), 1) != 0) fail("listen");
  if (::getsockname(listener.get(), reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    fail("getsockname");
  }

  const pid_t echo_pid = start_echo(c, listener.get());

  LogLinearHistogram round_trip = duration_histogram();
  LogLinearHistogram send_lag = duration_histogram();
  std::exception_ptr client_error;
  try {
    pin_to(c.client_core);
    const Fd conn(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (conn.get() < 0) fail("socket");
    if (::connect(conn.get(), reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
      fail("connect");
    }
    no_delay(conn.get());
    const Fd epoll_fd(epoll_for(conn.get()));
    const std::vector<char> request(static_cast<std::size_t>(c.request_bytes), 'm');
    std::vector<char> buffer(64 * 1024);
    const auto period = static_cast<std::int64_t>(1e9 / c.rate);
    const auto spin = static_cast<std::int64_t>(c.spin_us * 1000.0);
    const std::int64_t first = now_ns() + 10'000'000;  // 10 ms to settle
    for (int i = 0; i < c.warmup + c.count; ++i) {
      const std::int64_t intended = first + static_cast<std::int64_t>(i) * period;
      if (intended - spin > now_ns()) {
        std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(intended - spin)));
      }
      std::int64_t sent = now_ns();
      while (sent < intended) sent = now_ns();
      send_all(conn.get(), request);
      std::size_t replied = 0;
      while (replied < static_cast<std::size_t>(c.reply_bytes)) {
        std::size_t got = 0;
        if (!read_some(conn.get(), epoll_fd.get(), c.client_poll, buffer, got, kReplyTimeoutMs)) {
          throw std::runtime_error("loopback floor: the echo closed the connection");
        }
        replied += got;
      }
      const std::int64_t done = now_ns();
      if (i >= c.warmup) {
        round_trip.record(static_cast<std::uint64_t>(done - intended));
        send_lag.record(static_cast<std::uint64_t>(sent - intended));
      }
    }
  } catch (...) {
    client_error = std::current_exception();
  }
  // The client's close (its Fd is gone) ends the echo; after a failure it is killed.
  finish_echo(echo_pid, client_error != nullptr);
  if (client_error) std::rethrow_exception(client_error);

  return {{"mode", "floor"},
          {"config",
           {{"rate", c.rate},
            {"count", c.count},
            {"warmup", c.warmup},
            {"request_bytes", c.request_bytes},
            {"reply_bytes", c.reply_bytes},
            {"echo_core", c.echo_core},
            {"client_core", c.client_core},
            {"echo_poll", c.echo_poll},
            {"client_poll", c.client_poll},
            {"spin_us", c.spin_us}}},
          {"round_trip_us", histogram_json(round_trip)},
          {"send_lag_us", histogram_json(send_lag)}};
}

std::string floor_summary_text(const nlohmann::json& report) {
  const nlohmann::json& c = report["config"];
  const nlohmann::json& rt = report["round_trip_us"];
  const auto side = [](bool poll) { return poll ? "polling" : "sleeping"; };
  return fmt::format(
      "loopback floor ({} B -> {} B at {} Hz; echo {} on CPU {}, client {} on CPU {}): round trip "
      "p50 {:.1f} p90 {:.1f} p99 {:.1f} max {:.1f} us (n={})\n",
      c["request_bytes"].get<int>(), c["reply_bytes"].get<int>(), c["rate"].get<double>(),
      side(c["echo_poll"].get<bool>()), c["echo_core"].get<int>(),
      side(c["client_poll"].get<bool>()), c["client_core"].get<int>(), rt["p50"].get<double>(),
      rt["p90"].get<double>(), rt["p99"].get<double>(), rt["max"].get<double>(),
      rt["count"].get<std::uint64_t>());
}

}  // namespace stance::load
