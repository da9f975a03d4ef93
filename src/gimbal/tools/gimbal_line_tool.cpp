// robobim gimbal-line: prints protocol lines with their CRC, or checks lines.
#include <cstdio>
#include <iostream>
#include <string>

#include "robobim/gimbal/protocol.h"

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::printf(
        "Usage: robobim gimbal-line JSON...        print each JSON object as a protocol line\n"
        "       robobim gimbal-line --check [LINE]  decode lines (arguments or stdin)\n\n"
        "Example: robobim gimbal-line '{\"t\":\"hello\",\"v\":1,\"seq\":1}' > /dev/ttyACM0\n");
    return argc < 2 ? 2 : 0;
  }
  if (std::string(argv[1]) == "--check") {
    int bad = 0;
    auto check = [&](const std::string& line) {
      gp_msg m;
      const gp_result r = robobim::gimbal::decode(line, &m);
      if (r.code == GP_OK) {
        std::printf("ok    %s seq %u\n", gp_msg_type_name(m.type), m.seq);
      } else {
        std::printf("%-5s %s\n", gp_error_name(r.code), r.why);
        ++bad;
      }
    };
    if (argc > 2)
      for (int i = 2; i < argc; ++i) check(argv[i]);
    else
      for (std::string line; std::getline(std::cin, line);) check(line);
    return bad ? 1 : 0;
  }
  for (int i = 1; i < argc; ++i) {
    const std::string js = argv[i];
    std::printf("%s*%04X\n", js.c_str(), gp_crc16(js.data(), js.size()));
  }
  return 0;
}
