// The calibration CSV log (calib/log.h): arbitrary bytes as one log file, strict and with --skip-bad.
#include "calib/log.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool skip_bad = data[0] & 1;
  const auto path = ans::fuzz::scratch_file({data + 1, size - 1}, ".csv");
  ans::fuzz::accept_errors([&] {
    const ans::calib::MeasurementLog log = ans::calib::read_logs({path.string()}, skip_bad);
    (void)ans::calib::make_steps(log);
  });
  return 0;
}

extern "C" void ans_fuzz_seeds(void (*emit)(const std::uint8_t*, std::size_t)) {
  const std::string log =
      "episode,step,action,true_x,true_y,true_theta,odom_x,odom_y,odom_theta,t,collided,floor,battery\n"
      "a,0,start,0,0,0,5,5,1,0,0,carpet,12.1\n"
      "a,1,forward,0.25,0,0,5.25,5,1,0.5,0,carpet,12.0\n"
      "a,2,turn_left,0.25,0,0.2,5.25,5,1.2,1.0,1,tile,11.9\n"
      "b,0,start,1,1,0,0,0,0,0,0,tile,12\n"
      "b,1,turn_right,1,1,-0.26,0,0,-0.25,0.5,0,tile,12\n";
  for (const char mode : {'\0', '\1'}) {
    const std::string s = std::string(1, mode) + log;
    emit(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
  }
}
