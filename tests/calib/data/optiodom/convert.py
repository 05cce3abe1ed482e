#!/usr/bin/env python3
"""OptiOdom differential-drive runs (wheel encoder ticks + OptiTrack ground truth) -> `ans calib` measurement logs.

Usage: convert.py DATA_DIFF_DIR OUT.csv [--campaign june|winter|all] [--half even|odd|all] [--step-s 0.5]
                  [--episode-steps 100]
  DATA_DIFF_DIR is `data/diff` of github.com/sousarbarb/optiodom: <path>/<session>/<session>_metadata.csv (gear
  ratio, encoder counts, wheelbase Li, wheel diameters Di as the robot's odometry assumed them) and
  <session>_run-NN.csv rows `time_s, x_gt, y_gt, theta_gt, ticks_right, ticks_left` (50 ms cycles, synchronised).
--campaign picks the sessions of June 2020 or of December 2020 / January 2021 (the robot drove ~2.7x faster then);
--half every other session of each path, in the order of their ids (a base and a diagnosed log of disjoint runs).
Each step is a window of whole cycles: `true_*` the OptiTrack pose at its end, `odom_*` the wheel odometry with the
session's nominal wheel diameters and wheelbase integrated cycle by cycle as arcs (what the robot's own odometry
computed), action from the window's encoder turn rate (|w| < 0.1 rad/s: forward, else turn_left / turn_right).
Covariates: `path` (circular / square / ivanjko / free: the test path driven) and `session` (s + its id). The runs
log no commands, and a speed measured by the encoders in the same window would be a function of the odometry the
model predicts, not a covariate of it. Windows in which neither wheel turned are skipped (the episode goes on).
"""
import argparse, csv, glob, math, os


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def metadata(path):
    meta = {}
    for row in csv.reader(open(path)):
        if row and row[0].strip() != 'type':
            meta[row[0].strip()] = [float(x) for x in row[1:] if x.strip()]
    ticks_per_rev = meta['ngear'][0] * meta['encRes'][0]
    d_right, d_left = meta['Di'][0], meta['Di'][1]
    return math.pi * d_right / ticks_per_rev, math.pi * d_left / ticks_per_rev, meta['Li'][0]


def convert_run(path, kind, session, m_per_tick, step_s, episode_steps, out):
    rows = [[float(x) for x in r] for r in csv.reader(open(path)) if r]
    cycle_s = rows[1][0] - rows[0][0]
    per_step = max(1, round(step_s / cycle_s))
    run = os.path.basename(path).split('_run-')[1].split('.')[0]
    mr, ml, track = m_per_tick
    episodes = steps = 0
    step, odom = -1, None
    for i0 in range(0, len(rows) - per_step, per_step):
        window = rows[i0 + 1:i0 + per_step + 1]
        if all(r[4] == 0 and r[5] == 0 for r in window):
            continue
        if step < 0 or step >= episode_steps:
            episodes += 1
            step, odom = 0, [0.0, 0.0, 0.0]
            a = rows[i0]
            out.write(f'{session}_{run}_{episodes},0,start,{a[1]:.5f},{a[2]:.5f},{a[3]:.5f},0,0,0,{a[0]:.2f},'
                      f'{kind},{session}\n')
        x = y = th = 0.0
        for r in window:  # the increment in the window's start frame, cycle by cycle
            dr, dl = r[4] * mr, r[5] * ml
            ds, dth = (dr + dl) / 2, (dr - dl) / track
            x += ds * math.cos(th + dth / 2)
            y += ds * math.sin(th + dth / 2)
            th += dth
        c, s = math.cos(odom[2]), math.sin(odom[2])
        odom = [odom[0] + c * x - s * y, odom[1] + s * x + c * y, wrap(odom[2] + th)]
        w = th / (window[-1][0] - rows[i0][0])
        action = 'forward' if abs(w) < 0.1 else ('turn_left' if w > 0 else 'turn_right')
        b = window[-1]
        step += 1
        steps += 1
        out.write(f'{session}_{run}_{episodes},{step},{action},{b[1]:.5f},{b[2]:.5f},{wrap(b[3]):.5f},'
                  f'{odom[0]:.5f},{odom[1]:.5f},{odom[2]:.5f},{b[0]:.2f},{kind},{session}\n')
    return steps, episodes


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('data_diff')
    p.add_argument('out')
    p.add_argument('--campaign', choices=['june', 'winter', 'all'], default='all')
    p.add_argument('--half', choices=['even', 'odd', 'all'], default='all')
    p.add_argument('--step-s', type=float, default=0.5)
    p.add_argument('--episode-steps', type=int, default=100)
    a = p.parse_args()
    steps = episodes = 0
    with open(a.out, 'w') as out:
        out.write(f'# OptiOdom differential drive (Sousa et al., J Intell Robot Syst 2022; MIT licence), campaign '
                  f'{a.campaign}, sessions {a.half}: OptiTrack truth, wheel-encoder odometry at the nominal wheels; '
                  f'{a.step_s} s steps (tests/calib/data/optiodom)\n')
        out.write('episode,step,action,true_x,true_y,true_theta,odom_x,odom_y,odom_theta,t,path,session\n')
        for kind in sorted(os.listdir(a.data_diff)):
            sessions = [s for s in sorted(os.listdir(f'{a.data_diff}/{kind}'))
                        if a.campaign == 'all' or (s[2:4] == '06') == (a.campaign == 'june')]
            for k, session in enumerate(sessions):
                if a.half != 'all' and k % 2 != (a.half == 'odd'):
                    continue
                folder = f'{a.data_diff}/{kind}/{session}'
                m_per_tick = metadata(f'{folder}/{session}_metadata.csv')
                for run in sorted(glob.glob(f'{folder}/{session}_run-*.csv')):
                    n, e = convert_run(run, kind, 's' + session, m_per_tick, a.step_s, a.episode_steps, out)
                    steps += n
                    episodes += e
    print(f'{a.out}: {steps} steps, {episodes} episodes')


if __name__ == '__main__':
    main()
