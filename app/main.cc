#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <new>

#include "app/commands.h"
#include "app/exit_codes.h"
#include "lib/version.h"

int main(int argc, char** argv) {
  CLI::App app{std::string("plumb: a gravity-aware panorama stitcher.\n") +
               plumb::app::kExitCodesHelp};
  app.set_version_flag("--version", std::string("plumb ") + plumb::Version());
  app.require_subcommand(0, 1);
  int exit_code = plumb::app::kExitSuccess;
  plumb::app::AddSynthCommand(app, &exit_code);
  plumb::app::AddPairCommand(app, &exit_code);
  plumb::app::AddAlignCommand(app, &exit_code);
  plumb::app::AddStitchCommand(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? plumb::app::kExitSuccess : plumb::app::kExitUsage;
  } catch (const std::bad_alloc&) {
    // Last line of defence in a batch: a message and an exit code rather than an abort.
    std::cerr << "plumb: out of memory\n";
    return plumb::app::kExitStitchFailed;
  } catch (const std::exception& e) {
    std::cerr << "plumb: internal error: " << e.what() << "\n";
    return plumb::app::kExitStitchFailed;
  }
  if (app.get_subcommands().empty()) {
    std::cout << app.help();
    return plumb::app::kExitSuccess;
  }
  return exit_code;
}
