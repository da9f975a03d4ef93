#include "robobim/gimbal/virtual_mcu.h"
#include "robobim/common/raw_pty.h"

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "gimbal_app.h"
#include "gimbal_control.h"
#include "plant.h"

namespace robobim {
namespace gimbal {

struct VirtualMcu::Impl {
  gc_controller ctl;
  gplant plant;
  gapp app;
  std::string tx;  // bytes the firmware queued, not yet taken by the pty
  static constexpr size_t kTxCap = 64 * 1024;
};

static size_t vmcu_tx_free(void* ctx) {
  auto* impl = static_cast<VirtualMcu::Impl*>(ctx);
  return impl->tx.size() >= VirtualMcu::Impl::kTxCap ? 0 : VirtualMcu::Impl::kTxCap - impl->tx.size();
}
static void vmcu_write(void* ctx, const char* data, size_t len) {
  static_cast<VirtualMcu::Impl*>(ctx)->tx.append(data, len);
}

VirtualMcu::VirtualMcu() : VirtualMcu(Options()) {}
VirtualMcu::VirtualMcu(const Options& options) : opt_(options), impl_(new Impl) {}
VirtualMcu::~VirtualMcu() { stop(); }

bool VirtualMcu::start(std::string* error) {
  stop();
  RawPty pty;
  if (!openRawPty(&pty, error)) return false;
  // the slave is opened by the driver; keeping our copy open would hide
  // the driver's close (and EOF) from nobody, but it keeps the pty alive
  // between driver reconnects, like a USB device that stays plugged in
  ::close(pty.slave);
  master_fd_ = pty.master;
  slave_path_ = pty.slave_path;

  {
    std::lock_guard<std::mutex> lock(mutex_);
    gc_params p;
    gc_default_params(&p);
    p.inner_hz = opt_.inner_hz;
    p.outer_divider = opt_.outer_divider;
    gc_init(&impl_->ctl, &p);
    gplant_params pp;
    gplant_default_params(&pp);
    gplant_init(&impl_->plant, &pp, opt_.initial_angle);
    gapp_platform plat;
    std::memset(&plat, 0, sizeof(plat));
    plat.link.tx_free = vmcu_tx_free;
    plat.link.write = vmcu_write;
    plat.link.ctx = impl_.get();
    plat.link.bytes_per_s = opt_.baud / 10u;
    plat.hw = GP_HW_SIM;
    plat.reset_cause = opt_.reset_cause;
    plat.clock = GP_CLK_HSE_PLL;
    plat.fw_version = GAPP_FW_VERSION " vmcu";
    impl_->tx.clear();
    gapp_init(&impl_->app, &plat, &impl_->ctl, opt_.telemetry_hz);
  }
  running_.store(true);
  thread_ = std::thread(&VirtualMcu::run, this);
  return true;
}

void VirtualMcu::stop() {
  if (running_.exchange(false) && thread_.joinable()) thread_.join();
  if (master_fd_ >= 0) ::close(master_fd_);
  master_fd_ = -1;
}

void VirtualMcu::run() {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  uint64_t ticks = 0;
  char buf[4096];
  while (running_.load()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      Impl& s = *impl_;
      // control ticks due by the wall clock (catching up after a late wake-up)
      const double elapsed = std::chrono::duration<double>(clock::now() - t0).count();
      const uint64_t due = static_cast<uint64_t>(elapsed * opt_.inner_hz);
      while (ticks < due) {
        gc_output out;
        gc_tick(&s.ctl, gplant_encoder_count(&s.plant), &out);
        gapp_on_tick(&s.app);
        gplant_step(&s.plant, out.duty, out.enable, s.ctl.dt_inner);
        gapp_service(&s.app);
        ++ticks;
      }
      for (;;) {
        const ssize_t n = ::read(master_fd_, buf, sizeof(buf));
        if (n <= 0) break;
        gapp_receive(&s.app, buf, static_cast<size_t>(n));
      }
      gapp_service(&s.app);
      while (!s.tx.empty()) {
        const ssize_t n = ::write(master_fd_, s.tx.data(), s.tx.size());
        if (n <= 0) break;  // nobody reading (driver not connected): keep it
        s.tx.erase(0, static_cast<size_t>(n));
      }
      if (s.tx.size() > Impl::kTxCap) s.tx.erase(0, s.tx.size() - Impl::kTxCap);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
}

double VirtualMcu::trueAngle() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return impl_->plant.theta;
}
uint64_t VirtualMcu::mcuTimeUs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  gc_state s;
  gc_get_state(&impl_->ctl, &s);
  return s.time_us;
}
uint32_t VirtualMcu::faults() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return impl_->ctl.faults;
}
bool VirtualMcu::armed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return impl_->ctl.armed != 0;
}
uint32_t VirtualMcu::linesReceived() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return impl_->app.count.lines_in;
}
uint32_t VirtualMcu::errorsSent(int code) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return (code >= 0 && code < GP_ERR_COUNT) ? impl_->app.count.errors[code] : 0;
}
void VirtualMcu::setExternalTorque(float torque) {
  std::lock_guard<std::mutex> lock(mutex_);
  impl_->plant.external_torque = torque;
}

}  // namespace gimbal
}  // namespace robobim
