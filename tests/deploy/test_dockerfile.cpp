// deploy/docker/Dockerfile and compose.yaml, linted without Docker (none on the development machines, and
// hadolint is not a Debian package): the instructions the deployment relies on, packages that exist in
// deploy/install-deps.sh, a non-root runtime, the data volume, the /healthz HEALTHCHECK, and ENTRYPOINT
// flags that grainflowd accepts.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
const fs::path source = GRAINFLOW_SOURCE_DIR;

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Instruction {
  std::string keyword, args;
  int stage;  // 0 = first FROM
};

// Instructions with continuation lines joined and comments dropped.
std::vector<Instruction> parse_dockerfile(const fs::path& file) {
  std::istringstream in(read_file(file));
  std::vector<Instruction> out;
  std::string line, pending;
  int stage = -1;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    if (!line.empty() && line.back() == '\\') {
      pending += line.substr(0, line.size() - 1) + " ";
      continue;
    }
    const std::string full = pending + line;
    pending.clear();
    const auto start = full.find_first_not_of(" \t");
    const auto space = full.find(' ', start);
    Instruction ins{full.substr(start, space - start),
                    space == std::string::npos ? "" : full.substr(space + 1), stage};
    if (ins.keyword == "FROM") ins.stage = ++stage;
    out.push_back(ins);
  }
  return out;
}

// The packages of deploy/install-deps.sh: its `packages=(...)` list and `node_packages=(...)` (installed
// only where the machine has no Node.js/npm of its own).
std::set<std::string> install_deps_packages() {
  const std::string text = read_file(source / "deploy/install-deps.sh");
  std::set<std::string> names;
  for (const std::string array : {"\npackages=(", "\nnode_packages=("}) {
    const auto begin = text.find(array);
    if (begin == std::string::npos) continue;
    std::istringstream in(text.substr(begin + array.size()));
    for (std::string line; std::getline(in, line);) {  // up to the ')' that is not in a comment
      line = line.substr(0, line.find('#'));
      const auto close = line.find(')');
      std::istringstream words(line.substr(0, close));
      for (std::string w; words >> w;) names.insert(w);
      if (close != std::string::npos) break;
    }
  }
  return names;
}

std::vector<std::string> apt_packages(const std::string& run) {
  std::vector<std::string> names;
  const auto at = run.find("apt-get install");
  if (at == std::string::npos) return names;
  std::istringstream words(run.substr(at + 15, run.find("&&", at) - at - 15));
  for (std::string w; words >> w;)
    if (w[0] != '-') names.push_back(w);
  return names;
}

std::string help_text() {
  std::string out;
  FILE* p = ::popen((std::string("'") + GRAINFLOWD + "' --help 2>&1").c_str(), "r");
  if (!p) return out;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, p)) > 0) out.append(buffer, n);
  ::pclose(p);
  return out;
}

const fs::path dockerfile = source / "deploy/docker/Dockerfile";

TEST(Dockerfile, IsMultiStageOnDebian12WithASlimRuntime) {
  const auto ins = parse_dockerfile(dockerfile);
  // FROM ${NAME}: the default of the ARG before the first FROM (the base images are build arguments)
  std::map<std::string, std::string> defaults;
  for (const auto& i : ins)
    if (i.keyword == "ARG" && i.stage == -1 && i.args.find('=') != std::string::npos)
      defaults[i.args.substr(0, i.args.find('='))] = i.args.substr(i.args.find('=') + 1);
  std::vector<std::string> froms;
  for (const auto& i : ins) {
    if (i.keyword != "FROM") continue;
    std::string from = i.args;
    if (from.rfind("${", 0) == 0 && from.find('}') != std::string::npos) {
      const std::string name = from.substr(2, from.find('}') - 2);
      ASSERT_TRUE(defaults.count(name)) << "FROM " << from << ": no ARG " << name << " with a default";
      from = defaults[name] + from.substr(from.find('}') + 1);
    }
    froms.push_back(from);
  }
  ASSERT_GE(froms.size(), 2u);
  EXPECT_EQ(froms.front().rfind("debian:12 ", 0), 0u) << froms.front();
  EXPECT_EQ(froms.back().rfind("debian:12-slim", 0), 0u) << froms.back();
  for (const auto& i : ins) {
    if (i.keyword == "COPY" && i.stage == static_cast<int>(froms.size()) - 1) {
      EXPECT_NE(i.args.find("--from=build"), std::string::npos)
          << "the runtime copies from the build only: " << i.args;
    }
  }
}

TEST(Dockerfile, BuildPackagesComeFromInstallDepsAndTheRuntimeHasNoDevPackages) {
  const auto deps = install_deps_packages();
  ASSERT_GT(deps.size(), 10u);
  const auto ins = parse_dockerfile(dockerfile);
  int last_stage = 0;
  for (const auto& i : ins) last_stage = std::max(last_stage, i.stage);
  int build_packages = 0, runtime_packages = 0;
  for (const auto& i : ins) {
    if (i.keyword != "RUN") continue;
    for (const auto& p : apt_packages(i.args)) {
      if (i.stage < last_stage) {
        ++build_packages;
        EXPECT_TRUE(deps.count(p)) << p
                                   << " is installed in the build stage but not in deploy/install-deps.sh";
      } else {
        ++runtime_packages;
        EXPECT_EQ(p.find("-dev"), std::string::npos) << "runtime stage installs a -dev package: " << p;
      }
    }
  }
  EXPECT_GT(build_packages, 5);
  EXPECT_GT(runtime_packages, 0);
}

TEST(Dockerfile, RuntimeIsNonRootWithTheDataVolumeAndAHealthcheck) {
  const auto ins = parse_dockerfile(dockerfile);
  int last_stage = 0;
  for (const auto& i : ins) last_stage = std::max(last_stage, i.stage);
  std::string user, volume, health, entry;
  for (const auto& i : ins) {
    if (i.stage != last_stage) continue;
    if (i.keyword == "USER") user = i.args;
    if (i.keyword == "VOLUME") volume = i.args;
    if (i.keyword == "HEALTHCHECK") health = i.args;
    if (i.keyword == "ENTRYPOINT") entry = i.args;
  }
  EXPECT_FALSE(user.empty()) << "no USER: the runtime would run as root";
  EXPECT_NE(user, "root");
  EXPECT_NE(user, "0");
  EXPECT_NE(volume.find("/var/lib/grainflow"), std::string::npos) << volume;
  EXPECT_NE(health.find("/healthz"), std::string::npos) << health;
  // Reachable from outside the container, hence a token file (grainflowd refuses 0.0.0.0 without one).
  EXPECT_NE(entry.find(R"("--bind", "0.0.0.0")"), std::string::npos) << entry;
  EXPECT_NE(entry.find(R"("--token-file")"), std::string::npos) << entry;
  EXPECT_NE(entry.find(R"("--data-dir", "/var/lib/grainflow")"), std::string::npos) << entry;
}

TEST(Dockerfile, EntrypointFlagsAreFlagsGrainflowdAccepts) {
  const auto ins = parse_dockerfile(dockerfile);
  std::string entry;
  for (const auto& i : ins)
    if (i.keyword == "ENTRYPOINT") entry = i.args;
  const std::string help = help_text();
  ASSERT_NE(help.find("--data-dir"), std::string::npos) << help;
  // Every quoted JSON-array word that starts with "--" is a flag.
  int flags = 0;
  for (std::size_t at = entry.find("\"--"); at != std::string::npos; at = entry.find("\"--", at + 1)) {
    const std::size_t end = entry.find('"', at + 1);
    ASSERT_NE(end, std::string::npos) << entry;
    const std::string word = entry.substr(at + 1, end - at - 1);
    ++flags;
    EXPECT_NE(help.find(word + " "), std::string::npos) << word << " is not in grainflowd --help";
    at = end;
  }
  EXPECT_GE(flags, 4);
}

TEST(Dockerfile, ComposeHasANamedVolumeAndTheTokenSecretTheImageReads) {
  const std::string compose = read_file(source / "deploy/docker/compose.yaml");
  const std::string docker = read_file(dockerfile);
  EXPECT_NE(compose.find("grainflow-data:/var/lib/grainflow"), std::string::npos);
  EXPECT_NE(compose.find("\nvolumes:\n  grainflow-data:"), std::string::npos);
  EXPECT_NE(compose.find("\nsecrets:\n  grainflow_token:"), std::string::npos);
  EXPECT_NE(docker.find("/run/secrets/grainflow_token"), std::string::npos);
  EXPECT_NE(compose.find("dockerfile: deploy/docker/Dockerfile"), std::string::npos);
}

}  // namespace
