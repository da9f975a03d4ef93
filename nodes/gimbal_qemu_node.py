#!/usr/bin/python3
"""gimbal_qemu: runs the gimbal firmware's SIM image in qemu-system-arm
(-M netduinoplus2, USART1 on a pty), points a stable symlink (~link) at the
pty for the driver, and stops QEMU when the node shuts down.

Parameters:
  ~elf        firmware image (default firmware/stm32_gimbal/build/gimbal_sim.elf;
              built with make when missing)
  ~link       symlink to create to the pty (the driver's ~port)
  ~qemu       emulator binary (default qemu-system-arm)
  ~extra_args extra QEMU arguments (string)
Sets ~pty to the pty's real path.
"""
import os
import re
import shlex
import subprocess
import sys
import threading

import rospy


def main():
    rospy.init_node("gimbal_qemu")
    here = os.path.dirname(os.path.realpath(__file__))
    fw = os.path.normpath(os.path.join(here, "..", "..", "..", "firmware", "stm32_gimbal"))
    elf = rospy.get_param("~elf", os.path.join(fw, "build", "gimbal_sim.elf"))
    link = rospy.get_param("~link", "/tmp/robobim_gimbal_qemu.tty")
    qemu = rospy.get_param("~qemu", "qemu-system-arm")
    extra = shlex.split(rospy.get_param("~extra_args", ""))
    if not os.path.exists(elf):
        rospy.loginfo("gimbal_qemu: %s missing, building the firmware", elf)
        r = subprocess.run(["make", "-C", fw, "build/gimbal_sim.elf"], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
        if r.returncode != 0 or not os.path.exists(elf):
            rospy.logfatal("gimbal_qemu: cannot build %s:\n%s", elf, r.stdout[-3000:])
            sys.exit(1)
    cmd = [qemu, "-M", "netduinoplus2", "-nographic", "-monitor", "none", "-serial", "pty",
           "-kernel", elf] + extra
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                start_new_session=True)
    except OSError as e:
        rospy.logfatal("gimbal_qemu: cannot start %s: %s", qemu, e)
        sys.exit(1)
    pty = None
    for _ in range(50):
        line = proc.stdout.readline().decode(errors="replace")
        if not line and proc.poll() is not None:
            break
        m = re.search(r"(/dev/pts/\d+)", line)
        if m:
            pty = m.group(1)
            break
    if not pty:
        rospy.logfatal("gimbal_qemu: QEMU did not report a pty (exit %s)", proc.poll())
        proc.kill()
        sys.exit(1)

    def drain():  # keep QEMU's stdout from filling up, log what it says
        for raw in proc.stdout:
            rospy.logwarn("qemu: %s", raw.decode(errors="replace").rstrip())

    threading.Thread(target=drain, daemon=True).start()
    try:
        if os.path.lexists(link):
            os.unlink(link)
        os.symlink(pty, link)
    except OSError as e:
        rospy.logfatal("gimbal_qemu: cannot create %s: %s", link, e)
        proc.kill()
        sys.exit(1)
    rospy.set_param("~pty", pty)
    rospy.loginfo("gimbal_qemu: %s running, USART1 on %s (link %s), pid %d", os.path.basename(elf),
                  pty, link, proc.pid)

    def stop():
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if os.path.islink(link) and os.readlink(link) == pty:
            os.unlink(link)

    rospy.on_shutdown(stop)
    rate = rospy.Rate(5)
    while not rospy.is_shutdown():
        if proc.poll() is not None:
            rospy.logfatal("gimbal_qemu: QEMU exited with %s", proc.returncode)
            stop()
            sys.exit(1)
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break
    stop()


if __name__ == "__main__":
    main()
