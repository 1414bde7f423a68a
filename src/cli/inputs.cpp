#include "cli/inputs.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "meshpost/io.h"

namespace fs = std::filesystem;

namespace meshpost::cli {

// Inputs: files, directories (recursively, known extensions, sorted), @list files.
Result<std::vector<std::string>> expand_inputs(const std::vector<std::string>& args) {
    std::vector<std::string> out;
    for (const std::string& a : args) {
        if (a == "-") {
            out.push_back(a);
        } else if (a.size() > 1 && a[0] == '@') {
            std::ifstream in(a.substr(1));
            if (!in)
                return make_error(ErrorCode::Io, "cannot read the list file",
                                  SourceLocation{a.substr(1)});
            std::string line;
            while (std::getline(in, line)) {
                while (!line.empty() && (line.back() == '\r' || line.back() == ' '))
                    line.pop_back();
                if (line.empty() || line[0] == '#') continue;
                out.push_back(line);
            }
        } else if (fs::is_directory(a)) {
            std::vector<std::string> found;
            std::error_code ec;
            for (auto it = fs::recursive_directory_iterator(a, ec);
                 !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
                if (it->is_regular_file() &&
                    format_from_extension(it->path().string()) != Format::Auto)
                    found.push_back(it->path().string());
            }
            std::sort(found.begin(), found.end());
            out.insert(out.end(), found.begin(), found.end());
        } else {
            out.push_back(a);
        }
    }
    return out;
}

std::vector<std::string> shard(const std::vector<std::string>& all, unsigned index,
                               unsigned count) {
    std::vector<std::string> inputs;
    for (std::size_t i = 0; i < all.size(); ++i)
        if (i % count == index) inputs.push_back(all[i]);
    return inputs;
}

}  // namespace meshpost::cli
