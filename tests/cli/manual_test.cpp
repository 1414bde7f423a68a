// SPDX-License-Identifier: Apache-2.0
// The man page and the completions are generated from the tool's help
// (tools/generate/man.py); this fails when the committed ones are stale.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

std::string source(const std::string& rel) { return std::string(MESHPOST_SOURCE_DIR) + "/" + rel; }

int shell(const std::string& cmd) {
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string shell_out(const std::string& cmd) {
    std::string out;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) return out;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ::pclose(p);
    return out;
}

TEST(Manual, ManPageAndCompletionsMatchTheHelp) {
    EXPECT_EQ(shell("python3 " + source("tools/generate/man.py") + " " MESHPOST_CLI " --check"), 0)
        << "run tools/generate/man.py " MESHPOST_CLI;
}

TEST(Manual, ManPageRenders) {
    if (shell("command -v man >/dev/null 2>&1") != 0) GTEST_SKIP() << "no man";
    const std::string text =
        shell_out("MANWIDTH=80 man -l " + source("docs/man/meshpost.1") + " 2>&1");
    EXPECT_NE(text.find("EXIT STATUS"), std::string::npos) << text.substr(0, 400);
    EXPECT_NE(text.find("--max-output-faces"), std::string::npos);
    // Every warning on: a prose line that starts with '.' or '\'' is read as a
    // macro call and its text vanishes (".gz, .wrz, ..." did).
    if (shell("command -v groff >/dev/null 2>&1") != 0) GTEST_SKIP() << "no groff";
    EXPECT_EQ(shell_out("groff -man -ww -z " + source("docs/man/meshpost.1") + " 2>&1"), "");
}

TEST(Manual, BashCompletionCompletesCommandsAndFormats) {
    const std::string script = source("share/completions/meshpost.bash");
    EXPECT_EQ(shell_out("bash -c 'source " + script +
                        "; COMP_WORDS=(meshpost ref); COMP_CWORD=1; _meshpost; "
                        "echo ${COMPREPLY[@]}'"),
              "refine\n");
    EXPECT_EQ(shell_out("bash -c 'source " + script +
                        "; COMP_WORDS=(meshpost convert --to gl); COMP_CWORD=3; _meshpost; "
                        "echo ${COMPREPLY[@]}'"),
              "glb gltf\n");
    EXPECT_EQ(shell_out("bash -c 'source " + script +
                        "; COMP_WORDS=(meshpost info --max-inp); COMP_CWORD=2; _meshpost; "
                        "echo ${COMPREPLY[@]}'"),
              "--max-input-bytes\n");
}

// The zsh completion loads the way zsh loads it: from $fpath by compinit, which
// reads its "#compdef meshpost" line and binds it to the command; autoloaded, it
// defines the function _meshpost. zsh -n checks its syntax first.
TEST(Manual, ZshCompletionLoadsAndDefinesMeshpost) {
    if (shell("command -v zsh >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "no zsh (tools/setup.sh installs it)";
    const std::string dir = source("share/completions");
    EXPECT_EQ(shell_out("zsh -n " + dir + "/_meshpost 2>&1; echo rc=$?"), "rc=0\n");
    const std::string out =
        shell_out("t=$(mktemp -d) && HOME=$t zsh -f -c 'fpath=(" + dir +
                  " $fpath); autoload -U compinit; compinit -u -d $HOME/zcompdump; "
                  "print -r -- comp=${_comps[meshpost]}; autoload +X _meshpost && "
                  "print -r -- $(whence -w _meshpost)' 2>&1; rm -rf \"$t\"");
    EXPECT_NE(out.find("comp=_meshpost\n"), std::string::npos) << out;
    EXPECT_NE(out.find("_meshpost: function\n"), std::string::npos) << out;
    // Its body: the commands and the formats offered, as in the bash completion.
    const std::string body = shell_out("zsh -f -c 'fpath=(" + dir +
                                       " $fpath); autoload +X _meshpost; "
                                       "functions _meshpost' 2>&1");
    EXPECT_NE(body.find("'refine:Decode, refine, encode'"), std::string::npos) << body;
    EXPECT_NE(body.find("glb gltf drc"), std::string::npos) << body;
}

}  // namespace
