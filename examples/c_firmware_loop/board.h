/* board.h -- what the firmware loop needs from the hardware (one implementation per board).
 *
 * board_sim.c implements it with a simulated robot so that the example runs on a PC;
 * on a microcontroller these would read the localisation (odometry, motion capture, ...),
 * drive the four motor controllers and wait for a hardware timer. */
#ifndef BOARD_H
#define BOARD_H

#include "mecanum_controller.h"

/* Start the control timer at period dt (s) and put the robot at its start. */
void board_init(double dt);
/* Block until the next control tick; returns 0 when the run should end. */
int board_wait_tick(void);
/* The measured pose x, y (m), phi (rad) in the world frame. */
void board_read_pose(mecanum_real pose[3]);
/* Command the wheel speeds (rad/s): front_left, front_right, rear_left, rear_right. */
void board_write_wheels(const mecanum_real wheels[4]);
/* Report a controller status other than MECANUM_OK (log, LED, ...). */
void board_report(long tick, int status);

#endif
