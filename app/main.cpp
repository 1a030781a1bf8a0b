// thixodem: command-line entry point. Only wiring lives here: the subcommands register
// themselves from cmd_*.cpp (see commands.hpp).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include "app/commands.hpp"
#include "io/input_error.hpp"
#include "thixodem_version.hpp"

int main(int argc, char** argv) {
  CLI::App root{
      "thixodem — rest & shearing time-dependent DEM for the thixotropy of fresh concrete\n"
      "(method: Li, Cao, Guo, 'Numerical method for thixotropic behavior of fresh concrete')"};
  root.set_version_flag("--version", std::string("thixodem ") + thixodem::version + " (git " +
                                         thixodem::git_hash + ")");
  root.require_subcommand(1);

  int exit_code = 0;
  thixodem::app::add_kinetics_command(root, exit_code);
  thixodem::app::add_verify_command(root, exit_code);
  thixodem::app::add_dem_command(root, exit_code);
  thixodem::app::add_run_command(root, exit_code);
  thixodem::app::add_calibrate_command(root, exit_code);
  CLI::App* bench = root.add_subcommand("bench", "benchmarks (speed against error / throughput)");
  bench->require_subcommand(1);
  thixodem::app::add_bench_kinetics_command(*bench, exit_code);
  thixodem::app::add_bench_dem_command(*bench, exit_code);

  // A first word that is no command: CLI11 would say only "A subcommand is required".
  const auto unknown_command = [](const CLI::App& app, int at, int n, char** v) -> bool {
    if (at >= n) return false;
    const std::string word = v[at];
    if (word.empty() || word.front() == '-') return false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      if (sub->check_name(word)) return false;
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    std::cerr << "thixodem: unknown command '" << word << "'" << (at > 1 ? " after '" + std::string(v[1]) + "'" : "")
              << ": expected one of " << names << " (thixodem --help lists them)\n";
    return true;
  };
  if (unknown_command(root, 1, argc, argv)) return thixodem::io::exit_bad_input;
  if (argc > 1 && std::string(argv[1]) == "bench" && unknown_command(*bench, 2, argc, argv))
    return thixodem::io::exit_bad_input;

  try {
    root.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return root.exit(e);
  } catch (const CLI::ParseError& e) {
    root.exit(e);  // prints the message and usage hint
    return thixodem::io::exit_bad_input;
  } catch (const thixodem::io::InputError& e) {
    std::cerr << "thixodem: input error: " << e.what() << "\n";
    return thixodem::io::exit_bad_input;
  } catch (const std::exception& e) {
    std::cerr << "thixodem: error: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
