// `polychrome serve` as a process: the URL on the first stdout line, the API answering,
// SIGTERM ending it with status 0, and a second run resuming the saved scribbles.
#include <csignal>
#include <cstdio>
#include <filesystem>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "server_fixture.h"

namespace polychrome::test {
namespace {

namespace fs = std::filesystem;

struct ServeProcess {
  pid_t pid = -1;
  FILE* out = nullptr;
  std::string url;

  /// Starts `polychrome serve args...` with stdout on a pipe; reads the first line.
  explicit ServeProcess(const std::vector<std::string>& args) {
    // Everything the child needs is built before fork(): after it, only async-signal-safe calls.
    std::string bin = binary();
    std::vector<std::string> copy = args;
    std::vector<char*> argv;
    argv.push_back(bin.data());
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    int fds[2];
    if (pipe(fds) != 0) return;
    pid = fork();
    if (pid == 0) {
      dup2(fds[1], 1);
      close(fds[0]);
      close(fds[1]);
      execv(bin.c_str(), argv.data());
      _exit(127);
    }
    close(fds[1]);
    out = fdopen(fds[0], "r");
    char line[256];
    if (out && fgets(line, sizeof line, out)) {
      url = line;
      if (!url.empty() && url.back() == '\n') url.pop_back();
    }
  }
  int port() const { return std::stoi(url.substr(url.rfind(':') + 1)); }
  /// SIGTERM, then the exit status (128 + the signal when one ended it).
  int stop() {
    if (pid <= 0) return -1;
    kill(pid, SIGTERM);
    int status = 0;
    waitpid(pid, &status, 0);
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
  }
  ~ServeProcess() {
    if (pid > 0) stop();
    if (out) fclose(out);
  }
};

/// Polls /api/status until the preprocessing is over. The tests stop `serve` only then: a
/// SIGTERM during CHOLMOD's METIS ordering meets GKlib's own SIGTERM trap (gk_sigtrap), which
/// longjmps on the wrong thread; SIGINT is not trapped.
bool wait_ready(httplib::Client& c) {
  for (int i = 0; i < 1200; ++i) {
    auto r = c.Get("/api/status");
    if (r && r->status == 200 && parse_body(r)["state"] != "preprocessing") return parse_body(r)["state"] == "ready";
    usleep(50000);
  }
  return false;
}

TEST(ServeCommand, PrintsTheUrlServesAndResumes) {
  if (!file_exists(binary())) GTEST_SKIP() << binary() << " is not built";
  const std::string dir = temp_dir();
  const std::string mesh = dir + "/strip.off";
  {
    // Four unit quads in a row: 10 vertices, 4 faces (polygons stay polygons).
    write_text(mesh, "OFF\n10 4 0\n0 0 0\n1 0 0\n2 0 0\n3 0 0\n4 0 0\n0 1 0\n1 1 0\n2 1 0\n3 1 0\n4 1 0\n"
                     "4 0 1 6 5\n4 1 2 7 6\n4 2 3 8 7\n4 3 4 9 8\n");
  }
  const std::string session = dir + "/session";
  {
    ServeProcess p({"serve", mesh, "--port", "0", "--session-dir", session, "--quiet"});
    ASSERT_EQ(p.url.rfind("http://127.0.0.1:", 0), 0u) << "first line: '" << p.url << "'";
    ASSERT_EQ(p.url.back(), '/');
    httplib::Client c("127.0.0.1", p.port());
    c.set_read_timeout(60, 0);
    auto st = c.Get("/api/status");
    ASSERT_TRUE(st);
    EXPECT_EQ(parse_body(st)["mesh"]["faces"], 4);
    ASSERT_TRUE(wait_ready(c));
    auto r = c.Put("/api/scribbles",
                   R"({"format": "polychrome-scribbles", "version": 1, "strokes": [
                        {"color": "#ff0000", "points": [{"face": 0, "bary": [1, 0, 0]}]},
                        {"color": "#0000ff", "points": [{"face": 3, "bary": [0, 1, 0]}]}]})",
                   "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    auto ply = c.Get("/api/mesh.ply");
    ASSERT_EQ(ply->status, 200);
    EXPECT_NE(ply->body.find("element vertex 10\n"), std::string::npos);
    EXPECT_NE(ply->body.find("element face 4\n"), std::string::npos);  // the quads, as given
    EXPECT_EQ(p.stop(), 0);
  }
  EXPECT_EQ(parse_scribbles(read_text(session + "/scribbles.json")).strokes.size(), 2u);
  {
    // The same mesh and folder: the scribbles come back.
    ServeProcess p({"serve", mesh, "--port", "0", "--session-dir", session, "--quiet"});
    ASSERT_FALSE(p.url.empty());
    httplib::Client c("127.0.0.1", p.port());
    auto s = c.Get("/api/scribbles");
    ASSERT_TRUE(s);
    EXPECT_EQ(parse_scribbles(s->body).strokes.size(), 2u);
    ASSERT_TRUE(wait_ready(c));
    EXPECT_EQ(p.stop(), 0);
  }
  {
    // --scribbles replaces them and keeps the session's as scribbles.previous.json.
    write_text(dir + "/one.json", one_stroke_json(1, "#00ff00"));
    ServeProcess p({"serve", mesh, "--port", "0", "--session-dir", session, "--scribbles", dir + "/one.json", "-q"});
    ASSERT_FALSE(p.url.empty());
    httplib::Client c("127.0.0.1", p.port());
    EXPECT_EQ(parse_scribbles(c.Get("/api/scribbles")->body).strokes.size(), 1u);
    EXPECT_EQ(parse_scribbles(read_text(session + "/scribbles.previous.json")).strokes.size(), 2u);
    ASSERT_TRUE(wait_ready(c));
    EXPECT_EQ(p.stop(), 0);
  }
}

TEST(ServeCommand, BadInputExitsWithStatus1) {
  if (!file_exists(binary())) GTEST_SKIP() << binary() << " is not built";
  const std::string dir = temp_dir();
  std::string out;
  EXPECT_EQ(run(binary() + " serve " + dir + "/missing.off --port 0", &out), 1) << out;
  write_text(dir + "/tri.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  write_text(dir + "/bad.json", one_stroke_json(5, "#ff0000"));  // face 5 of a 1-face mesh
  EXPECT_EQ(run(binary() + " serve " + dir + "/tri.off --port 0 --scribbles " + dir + "/bad.json", &out), 1)
      << out;
  EXPECT_NE(out.find("bad.json"), std::string::npos) << out;
  EXPECT_EQ(run(binary() + " serve " + dir + "/tri.off --port 70000", &out), 2) << out;
}

TEST(ServeCommand, ATakenPortIsAnError) {
  if (!file_exists(binary())) GTEST_SKIP() << binary() << " is not built";
  RunningServer srv;
  const std::string dir = temp_dir();
  write_text(dir + "/tri.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  std::string out;
  EXPECT_EQ(run(binary() + " serve " + dir + "/tri.off --session-dir " + dir + "/s --port " +
                    std::to_string(srv.port),
                &out),
            1)
      << out;
  EXPECT_NE(out.find("cannot listen"), std::string::npos) << out;
}

}  // namespace
}  // namespace polychrome::test
