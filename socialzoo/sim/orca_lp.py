"""The linear programs of RVO2's ORCA step (numba, float64, m/s).

A half-plane ("ORCA line") is a row ``(point_x, point_y, dir_x, dir_y)`` of a float64
array: a velocity v is admissible when it lies on the left of the directed line,
``det(dir, point - v) <= 0``. Lines are processed in row order, as RVO2 does:

* :func:`linear_program1` optimises on one line, clipped by the lines before it and by
  the max-speed disc;
* :func:`linear_program2` is the incremental (randomisation-free) 2-D program: the
  velocity closest to the preferred one inside every half-plane and the disc; it returns
  the index of the first line it could not satisfy (``n_lines`` on success);
* :func:`linear_program3` is the fallback when the 2-D program is infeasible: it
  minimises the largest violation of the lines from ``n_obstacle_lines`` on, keeping the
  first ``n_obstacle_lines`` (static obstacles) hard.
"""

from __future__ import annotations

import math

import numba as nb

#: RVO2's tolerance for parallel lines and the "already covered" test (RVO_EPSILON).
RVO_EPSILON = 1e-5


@nb.njit(cache=True, error_model="numpy", inline="always")
def linear_program1(lines, line_no, radius, opt_x, opt_y, direction_opt):
    """Best point on line ``line_no`` within the lines before it and the disc.

    Args:
        lines: [L, 4] half-planes.
        line_no: the line to optimise on.
        radius: max-speed disc radius (m/s).
        opt_x, opt_y: preferred velocity, or a unit direction when ``direction_opt``.
        direction_opt: maximise along (opt_x, opt_y) instead of the closest point.

    Returns:
        (feasible, x, y); (x, y) is meaningless when not feasible.
    """
    px = lines[line_no, 0]
    py = lines[line_no, 1]
    dx = lines[line_no, 2]
    dy = lines[line_no, 3]
    dot = px * dx + py * dy
    disc = dot * dot + radius * radius - (px * px + py * py)
    if disc < 0.0:
        return False, 0.0, 0.0  # the disc lies entirely outside this line
    root = math.sqrt(disc)
    t_left = -dot - root
    t_right = -dot + root
    for i in range(line_no):
        qx = lines[i, 0]
        qy = lines[i, 1]
        ex = lines[i, 2]
        ey = lines[i, 3]
        denominator = dx * ey - dy * ex
        numerator = ex * (py - qy) - ey * (px - qx)
        if abs(denominator) <= RVO_EPSILON:
            if numerator < 0.0:  # (almost) parallel and on the wrong side
                return False, 0.0, 0.0
            continue
        t = numerator / denominator
        if denominator >= 0.0:
            if t < t_right:  # line i bounds line_no on the right
                t_right = t
        elif t > t_left:  # ... on the left
            t_left = t
        if t_left > t_right:
            return False, 0.0, 0.0
    if direction_opt:
        t = t_right if opt_x * dx + opt_y * dy > 0.0 else t_left
    else:
        t = dx * (opt_x - px) + dy * (opt_y - py)
        if t < t_left:
            t = t_left
        elif t > t_right:
            t = t_right
    return True, px + t * dx, py + t * dy


@nb.njit(cache=True, error_model="numpy", inline="always")
def linear_program2(lines, n_lines, radius, opt_x, opt_y, direction_opt):
    """Incremental 2-D program over the first ``n_lines`` lines and the disc.

    Returns:
        (fail, x, y): ``fail == n_lines`` when every line is satisfied, else the index
        of the first infeasible line, with (x, y) the optimum of the lines before it.
    """
    if direction_opt:
        rx = opt_x * radius
        ry = opt_y * radius
    elif opt_x * opt_x + opt_y * opt_y > radius * radius:
        inv = 1.0 / math.sqrt(opt_x * opt_x + opt_y * opt_y)
        rx = opt_x * inv * radius
        ry = opt_y * inv * radius
    else:
        rx = opt_x
        ry = opt_y
    for i in range(n_lines):
        if lines[i, 2] * (lines[i, 1] - ry) - lines[i, 3] * (lines[i, 0] - rx) > 0.0:
            ok, nx, ny = linear_program1(lines, i, radius, opt_x, opt_y, direction_opt)
            if not ok:
                return i, rx, ry
            rx = nx
            ry = ny
    return n_lines, rx, ry


@nb.njit(cache=True, error_model="numpy")
def linear_program3(lines, n_lines, n_obstacle_lines, begin_line, radius, rx, ry, proj):
    """Minimise the largest violation of the agent lines, obstacle lines kept hard.

    Args:
        lines: [L, 4] half-planes, the ``n_obstacle_lines`` obstacle lines first.
        n_lines: number of lines in use.
        n_obstacle_lines: leading lines that stay hard constraints.
        begin_line: first line the 2-D program failed on.
        radius: max-speed disc radius (m/s).
        rx, ry: the 2-D program's partial result (m/s).
        proj: [L, 4] scratch for the projected lines.

    Returns:
        (x, y) the velocity (m/s).
    """
    for k in range(n_obstacle_lines):
        proj[k, 0] = lines[k, 0]
        proj[k, 1] = lines[k, 1]
        proj[k, 2] = lines[k, 2]
        proj[k, 3] = lines[k, 3]
    distance = 0.0
    for i in range(begin_line, n_lines):
        pix = lines[i, 0]
        piy = lines[i, 1]
        dix = lines[i, 2]
        diy = lines[i, 3]
        if dix * (piy - ry) - diy * (pix - rx) > distance:
            n_proj = n_obstacle_lines
            for j in range(n_obstacle_lines, i):
                pjx = lines[j, 0]
                pjy = lines[j, 1]
                djx = lines[j, 2]
                djy = lines[j, 3]
                determinant = dix * djy - diy * djx
                if abs(determinant) <= RVO_EPSILON:
                    if dix * djx + diy * djy > 0.0:
                        continue  # parallel, same direction: line j adds nothing
                    qx = 0.5 * (pix + pjx)
                    qy = 0.5 * (piy + pjy)
                else:
                    t = (djx * (piy - pjy) - djy * (pix - pjx)) / determinant
                    qx = pix + t * dix
                    qy = piy + t * diy
                ex = djx - dix
                ey = djy - diy
                inv = 1.0 / math.sqrt(ex * ex + ey * ey)
                proj[n_proj, 0] = qx
                proj[n_proj, 1] = qy
                proj[n_proj, 2] = ex * inv
                proj[n_proj, 3] = ey * inv
                n_proj += 1
            fail, nx, ny = linear_program2(proj, n_proj, radius, -diy, dix, True)
            if fail >= n_proj:
                # A failure can only come from rounding; RVO2 then keeps the old result.
                rx = nx
                ry = ny
            distance = dix * (piy - ry) - diy * (pix - rx)
    return rx, ry
