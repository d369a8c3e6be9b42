// Figures as SVG through gnuplot. Why gnuplot: it is a Debian package (gnuplot-nox, no X
// needed), its SVG terminal writes publication-quality vector figures with log axes, error
// bars, dash types and markers, and it has decades of use behind it, so tagnav keeps no chart
// engine of its own (SPEC §2.4, issue 7). The data go inline into the script as `$name << EOD`
// blocks and the SVG comes back on gnuplot's stdout, so no temporary files are involved.
// gnuplot runs through posix_spawnp with pipes (no shell: nothing in a title can be
// interpreted as a command), and its stderr becomes the message of the tagnav::Error thrown
// when it fails: the library never prints.
#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "figure_style.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "text_format.hpp"

extern char** environ;  // POSIX: the environment passed on to gnuplot

namespace tagnav::report {
namespace {

constexpr const char* kGnuplot = "gnuplot";
// gnuplot's complaint is kept whole up to this size; beyond it the start says what went wrong.
constexpr std::size_t kMaxMessageChars = 2000;

[[noreturn]] void fail(const std::string& what, const std::string& message) {
  throw Error(what, 0, "", message);
}

[[noreturn]] void fail_errno(const std::string& what, const std::string& call) {
  fail(what, call + ": " + std::strerror(errno));
}

// Owns one file descriptor.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() { reset(); }
  [[nodiscard]] int get() const { return fd_; }
  [[nodiscard]] bool open() const { return fd_ >= 0; }
  void reset() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  void adopt(int fd) {
    reset();
    fd_ = fd;
  }

 private:
  int fd_ = -1;
};

struct ProcessResult {
  int status = 0;  // as waitpid reports it
  std::string out, err;
};

// Runs `argv` (looked up on PATH) with `input` on its stdin and collects stdout and stderr.
// stdin is a socket so that a child dying early gives EPIPE (send with MSG_NOSIGNAL), not a
// SIGPIPE that would kill the caller. All three streams are served from one poll loop, so a
// child that writes much before reading all its input cannot dead-lock us.
ProcessResult run_process(const std::vector<std::string>& argv, std::string_view input,
                          const std::string& what) {
  int in[2], out[2], err[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, in) != 0) fail_errno(what, "socketpair");
  Fd in_parent(in[0]), in_child(in[1]);
  if (::pipe2(out, O_CLOEXEC) != 0) fail_errno(what, "pipe2");
  Fd out_parent(out[0]), out_child(out[1]);
  if (::pipe2(err, O_CLOEXEC) != 0) fail_errno(what, "pipe2");
  Fd err_parent(err[0]), err_child(err[1]);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  // dup2 onto 0/1/2 clears close-on-exec there; every other descriptor of ours is CLOEXEC,
  // so the child holds no copy of our ends (it would never see end of input otherwise).
  posix_spawn_file_actions_adddup2(&actions, in_child.get(), STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out_child.get(), STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_child.get(), STDERR_FILENO);
  std::vector<char*> args;
  for (const auto& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    fail(what, argv[0] + std::string(": cannot start: ") + std::strerror(spawned) +
                   (spawned == ENOENT ? " (not on PATH; Debian package gnuplot-nox)" : ""));
  }
  in_child.reset();
  out_child.reset();
  err_child.reset();
  for (const Fd* fd : {&in_parent, &out_parent, &err_parent})
    ::fcntl(fd->get(), F_SETFL, ::fcntl(fd->get(), F_GETFL) | O_NONBLOCK);

  ProcessResult result;
  std::size_t written = 0;
  if (input.empty()) in_parent.reset();
  while (in_parent.open() || out_parent.open() || err_parent.open()) {
    pollfd fds[3] = {{in_parent.get(), POLLOUT, 0},
                     {out_parent.get(), POLLIN, 0},
                     {err_parent.get(), POLLIN, 0}};  // poll ignores negative descriptors
    if (::poll(fds, 3, -1) < 0) {
      if (errno == EINTR) continue;
      fail_errno(what, "poll");
    }
    if (fds[0].revents != 0) {
      const ssize_t n =
          ::send(in_parent.get(), input.data() + written, input.size() - written, MSG_NOSIGNAL);
      if (n > 0) written += static_cast<std::size_t>(n);
      // EPIPE: the child stopped reading (it failed); its stderr says why.
      if ((n < 0 && errno != EAGAIN && errno != EINTR) || written == input.size())
        in_parent.reset();
    }
    for (int k = 1; k <= 2; ++k) {
      if (fds[k].revents == 0) continue;
      Fd& fd = k == 1 ? out_parent : err_parent;
      std::string& sink = k == 1 ? result.out : result.err;
      char buffer[65536];
      const ssize_t n = ::read(fd.get(), buffer, sizeof buffer);
      if (n > 0) {
        sink.append(buffer, static_cast<std::size_t>(n));
      } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
        fd.reset();
      }
    }
  }
  while (::waitpid(pid, &result.status, 0) < 0) {
    if (errno != EINTR) fail_errno(what, "waitpid");
  }
  return result;
}

// gnuplot single-quoted string: no escapes are processed inside, '' is a literal quote, and a
// line break would end the command.
std::string gnuplot_string(std::string_view text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'') {
      out += "''";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

bool drawable(double x, double y, const Figure& figure) {
  return std::isfinite(y) && !(figure.log_x && x <= 0) && !(figure.log_y && y <= 0);
}

std::string plot_style(const Series& series, bool spread) {
  switch (series.style) {
    case Series::Style::kLines:
      return spread ? "yerrorlines ps 0" : "lines";
    case Series::Style::kPoints:
      return spread ? "yerrorbars" : "points";
    case Series::Style::kLinesPoints:
      break;
  }
  return spread ? "yerrorlines" : "linespoints";
}

// Smallest and largest value drawn on a log axis.
struct LogExtent {
  double min = HUGE_VAL, max = -HUGE_VAL;
  void add(double value) {
    if (!std::isfinite(value) || value <= 0) return;
    min = std::min(min, value);
    max = std::max(max, value);
  }
  [[nodiscard]] bool empty() const { return min > max; }
};

// A log axis spanning at most this many decades also gets labels at 2 and 5 of each decade.
constexpr double kMaxDecadesWithSubTicks = 3.0;

// gnuplot widens a log axis to whole decades, which leaves most of a 0.5-4 m plot empty: the
// range is set to the data with a 5 % margin (in decades) instead, and a short axis gets the
// 2 and 5 of each decade labelled so that it still reads.
void log_axis(std::ostringstream& script, char axis, const LogExtent& extent) {
  const double margin = std::max(0.05 * std::log10(extent.max / extent.min), 0.05);  // decades
  const double low = extent.min / std::pow(10.0, margin);
  const double high = extent.max * std::pow(10.0, margin);
  script << "set " << axis << "range [" << detail::shortest_double(low) << ':'
         << detail::shortest_double(high) << "]\n";
  if (std::log10(high / low) > kMaxDecadesWithSubTicks) return;
  std::string ticks;
  for (int decade = static_cast<int>(std::floor(std::log10(low)));
       decade <= static_cast<int>(std::ceil(std::log10(high))); ++decade) {
    for (const double mantissa : {2.0, 5.0}) {
      const double tick = mantissa * std::pow(10.0, decade);
      if (tick < low || tick > high) continue;
      ticks += (ticks.empty() ? "" : ", ") + detail::shortest_double(tick);
    }
  }
  if (!ticks.empty()) script << "set " << axis << "tics add (" << ticks << ")\n";
}

// The whole script; kept apart from the process so the text can be reasoned about on its own.
std::string gnuplot_script(const Figure& figure) {
  std::ostringstream script;
  script << "set terminal svg size 800,500 dynamic enhanced font 'sans,11'\n"
            "set encoding utf8\n"
            // Text is shown as given: enhanced mode would turn '_' in "y_low" into a subscript.
            "set title "
         << gnuplot_string(figure.title) << " noenhanced\nset xlabel "
         << gnuplot_string(figure.x_label) << " noenhanced\nset ylabel "
         << gnuplot_string(figure.y_label)
         << " noenhanced\n"
            "set key below\n"
            "set grid lc rgb '#dddddd'\n"
            "set bars small\n";
  if (figure.log_x) script << "set logscale x\nset mxtics\n";
  if (figure.log_y) script << "set logscale y\nset mytics\n";

  bool any_point = false;
  LogExtent x_extent, y_extent;
  for (std::size_t s = 0; s < figure.series.size(); ++s) {
    const Series& series = figure.series[s];
    const bool spread = !series.y_low.empty();
    script << "$s" << s << " << EOD\n";
    bool gap_written = true;  // no blank line before the first point
    for (std::size_t i = 0; i < series.x.size(); ++i) {
      const double x = series.x[i], y = series.y[i];
      if (!drawable(x, y, figure)) {
        // A blank line in a data block breaks the curve there: a NaN is a gap, not a bridge.
        if (!gap_written) script << '\n';
        gap_written = true;
        continue;
      }
      script << detail::shortest_double(x) << ' ' << detail::shortest_double(y);
      x_extent.add(x);
      y_extent.add(y);
      if (spread) {
        const double low = std::isnan(series.y_low[i]) ? y : series.y_low[i];
        const double high = std::isnan(series.y_high[i]) ? y : series.y_high[i];
        script << ' ' << detail::shortest_double(low) << ' ' << detail::shortest_double(high);
        y_extent.add(low);
        y_extent.add(high);
      }
      script << '\n';
      gap_written = false;
      any_point = true;
    }
    script << "EOD\n";
  }
  if (!any_point) {
    // gnuplot refuses to autoscale without data; an empty figure still gets its axes.
    script << "set xrange [" << (figure.log_x ? "1:10" : "0:1") << "]\nset yrange ["
           << (figure.log_y ? "1:10" : "0:1")
           << "]\nset label 1 'no data' at graph 0.5, graph 0.5 center\n";
  } else {
    if (figure.log_x) log_axis(script, 'x', x_extent);
    if (figure.log_y) log_axis(script, 'y', y_extent);
  }

  script << "plot ";
  std::size_t published_index = 0, measured_index = 0;
  for (std::size_t s = 0; s < figure.series.size(); ++s) {
    const Series& series = figure.series[s];
    const bool spread = !series.y_low.empty();
    const auto marker = detail::series_marker(
        series.published ? published_index++ : measured_index++, series.published);
    if (s) script << ", \\\n     ";
    script << "$s" << s << " using " << (spread ? "1:2:3:4" : "1:2") << " with "
           << plot_style(series, spread) << " lc rgb '" << detail::series_colour(s) << "'"
           << " lw 1.5 dt " << (series.published ? 2 : 1) << " pt " << marker.gnuplot_point_type
           << " title " << gnuplot_string(detail::legend_name(series)) << " noenhanced";
  }
  script << '\n';
  return script.str();
}

}  // namespace

void write_figure_svg(const Figure& figure, const std::filesystem::path& path) {
  validate(figure);
  const std::string what = path.string();
  const ProcessResult result = run_process({kGnuplot}, gnuplot_script(figure), what);
  if (!WIFEXITED(result.status) || WEXITSTATUS(result.status) != 0 || result.out.empty()) {
    std::string message = result.err.substr(0, kMaxMessageChars);
    while (!message.empty() && (message.back() == '\n' || message.back() == ' '))
      message.pop_back();
    const std::string how = WIFEXITED(result.status)
                                ? "exit " + std::to_string(WEXITSTATUS(result.status))
                                : "signal " + std::to_string(WTERMSIG(result.status));
    fail(what, "gnuplot failed for figure '" + figure.id + "' (" + how +
                   (message.empty() ? std::string(", no SVG written)") : "): " + message));
  }
  std::ofstream file(path, std::ios::binary);
  if (!file) fail(what, "cannot open for writing");
  file << result.out;
  file.flush();
  if (!file) fail(what, "write failed");
}

bool svg_figures_available() {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return false;
  std::string_view dirs(path);
  while (true) {
    const auto colon = dirs.find(':');
    std::string dir(dirs.substr(0, colon));
    if (dir.empty()) dir = ".";  // POSIX: an empty PATH entry is the current directory
    const std::string candidate = dir + "/" + kGnuplot;
    struct stat info {};
    if (::stat(candidate.c_str(), &info) == 0 && S_ISREG(info.st_mode) &&
        ::access(candidate.c_str(), X_OK) == 0)
      return true;
    if (colon == std::string_view::npos) return false;
    dirs.remove_prefix(colon + 1);
  }
}

}  // namespace tagnav::report
