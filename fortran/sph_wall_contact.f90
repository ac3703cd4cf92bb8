!> Walls that fluid cannot cross (physics.wall_contact): the kinematic condition u . n = u_w . n
!> at a wall of particle layers, kept at the end of every step.
!>
!> Over walls of particle layers (dynamic, extrapolated, mDBC) nothing but the pressure of the
!> wall particles holds the fluid off, and that pressure is the fluid's own (mDBC: extrapolated
!> from the ghost node) with no stiffening as a particle closes in.  At low viscosity a fast
!> sheet of water driven into a corner (a bore running along the berm's crest into the wall,
!> the backwash at the paddle) can carry a particle through the face; once between the wall's
!> layers nothing pushes it out, it sinks through them and is stretched there until the run
!> stops on its density.  Here a fluid particle found behind the face of the wall particle
!> nearest to it is put back on the face, x_i <- x_i - g n_b (g < 0 its signed distance to
!> the face, n_b that particle's wall normal), and the part of its velocity that closes on
!> the wall, (u_i - u_b) . n_b < 0, is taken out: a perfectly inelastic contact in the normal
!> direction, the tangential velocity kept.  The face lies wall_depth in front of each wall
!> particle along its normal (sph_mdbc's ghost construction).  Only a particle that has just
!> crossed (by at most MAX_PUSH particle spacings; a step moves a particle by a few hundredths
!> of one) is put back, and only by the wall particle it is beside (tangential offset at
!> most TANGENT spacings), so that water which went over a wall and lies behind it or on its
!> top is left where it is.  In a concave corner (the bed and the paddle's face, the toe of the
!> berm, the berm's crest and the breakwater wall) the nearest wall particle may be one of the
!> other wall, in front of whose face the particle still is while it has crossed the other's
!> (at the paddle's foot the paddle's layers reach down into the bed's, and a particle just under
!> the bed's face beside the paddle is nearer to them): a wall particle that is not the nearest
!> puts the particle back as well when it stands in front of the nearest one's face (two walls
!> bounding the same water; at a convex corner the other wall's particles stand behind it), the
!> deepest such crossing first.  The momentum taken out, m_i (u_i - u_b) . n_b n_b, is the wall's
!> impulse: it is added to the force the wall particle records for the step (fx, fz; sph_gauges
!> sums them per wall), as m_i ((u_i - u_b) . n_b) n_b / dt, so that the wall force keeps the
!> whole momentum the fluid gives up.  Each fluid particle reads wall particles only and
!> writes only itself, and the impulses are added to the walls afterwards in particle order:
!> the result does not depend on the number of threads.
module sph_wall_contact
  use sph_kinds, only: dp
  use sph_state
  use sph_neighbours, only: grid_cell_range, grid_cell_xz, grid_epoch, MAX_LIST
  implicit none
  private
  public :: keep_fluid_out_of_walls

  !> fluid particles put back on a wall's face since the run began (checkpoints carry it)
  integer, public :: n_wall_contacts_total = 0
  real(dp), parameter :: MAX_PUSH = 0.25_dp    !< deepest crossing put back (particle spacings)
  real(dp), parameter :: TANGENT = 0.75_dp     !< widest tangential offset from the wall particle
  !> by fluid particle, in the last pass: the wall particle it hit (0: none) and its closing speed
  integer, allocatable :: wall_hit(:)
  real(dp), allocatable :: hit_speed(:)
  !> Wall particles near each fluid particle: those within 1.5 dp + 3 skin h of it in the
  !> 3 x 3 cells around its cell, in the order of that scan, kept from one sort to the next
  !> (sph_neighbours' grid_epoch).  Both move at most skin h from where the sort put them
  !> (and a fluid particle by a step more when the contact is checked, before the sort's
  !> check), so every wall particle within 1.5 dp until the next sort is among them, met in
  !> the scan's order: the nearest found is the scan's.  Most fluid particles have none; the
  !> scan of 9 cells at every step was a seventh of a run's time.
  integer, allocatable :: near_start(:), near_list(:)
  integer :: near_epoch = -1

contains

  !> Put back the fluid particles that have crossed a wall's face; returns how many.
  subroutine keep_fluid_out_of_walls(dt, n_put_back)
    real(dp), intent(in) :: dt              !< the step just taken (s)
    integer, intent(out) :: n_put_back
    integer :: i, k, j, nearest, hit
    real(dp) :: s, rx, rz, r2, best, gap, vn, reach2, deepest

    n_put_back = 0
    if (allocated(wall_hit)) then
      if (size(wall_hit) /= ps%n) deallocate(wall_hit, hit_speed)
    end if
    if (.not. allocated(wall_hit)) allocate(wall_hit(ps%n), hit_speed(ps%n))
    s = cfg%dp_fluid
    reach2 = (1.5_dp * s)**2
    if (near_epoch /= grid_epoch .or. .not. allocated(near_start)) &
      call build_near_lists((1.5_dp * s + 3.0_dp * cfg%skin * cfg%h)**2)
    !$omp parallel do schedule(dynamic, 64) reduction(+:n_put_back) &
    !$omp   private(k, j, nearest, hit, rx, rz, r2, best, gap, vn, deepest)
    do i = 1, ps%n
      wall_hit(i) = 0
      if (ps%kind(i) /= FLUID) cycle
      nearest = 0
      best = reach2
      do k = near_start(i) + 1, near_start(i + 1)
        j = near_list(k)
        rx = ps%x(i) - ps%x(j)
        rz = ps%z(i) - ps%z(j)
        r2 = rx * rx + rz * rz
        if (r2 < best) then
          best = r2
          nearest = j
        end if
      end do
      if (nearest == 0) cycle
      ! the nearest wall particle's crossing, or in a concave corner the deepest crossing of a
      ! wall particle that stands in front of the nearest one's face
      hit = 0
      deepest = 0.0_dp
      do k = near_start(i) + 1, near_start(i + 1)
        j = near_list(k)
        rx = ps%x(i) - ps%x(j)
        rz = ps%z(i) - ps%z(j)
        if (rx * rx + rz * rz >= reach2) cycle
        gap = crossing(j, rx, rz, s)
        if (.not. (gap < deepest)) cycle
        if (j /= nearest) then
          if (face_distance(nearest, ps%x(j), ps%z(j)) < 0.0_dp) cycle
        end if
        deepest = gap
        hit = j
      end do
      if (hit == 0) cycle
      j = hit
      gap = deepest
      ps%x(i) = ps%x(i) - gap * ps%nx(j)
      ps%z(i) = ps%z(i) - gap * ps%nz(j)
      vn = (ps%u(i) - ps%u(j)) * ps%nx(j) + (ps%w(i) - ps%w(j)) * ps%nz(j)
      if (vn < 0.0_dp) then
        ps%u(i) = ps%u(i) - vn * ps%nx(j)
        ps%w(i) = ps%w(i) - vn * ps%nz(j)
        wall_hit(i) = j
        hit_speed(i) = vn
      end if
      n_put_back = n_put_back + 1
    end do
    !$omp end parallel do
    if (n_put_back > 0) then
      do i = 1, ps%n
        j = wall_hit(i)
        if (j == 0) cycle
        ps%fx(j) = ps%fx(j) + ps%mass(i) * hit_speed(i) * ps%nx(j) / dt
        ps%fz(j) = ps%fz(j) + ps%mass(i) * hit_speed(i) * ps%nz(j) / dt
      end do
    end if
    n_wall_contacts_total = n_wall_contacts_total + n_put_back
  end subroutine keep_fluid_out_of_walls

  !> The signed distance of a point (rx, rz from wall particle j) behind j's face when it has
  !> just crossed it beside j (at most MAX_PUSH spacings in, at most TANGENT spacings across
  !> j's normal); 0 otherwise.
  pure real(dp) function crossing(j, rx, rz, s) result(gap)
    integer, intent(in) :: j
    real(dp), intent(in) :: rx, rz, s
    real(dp) :: sn, st
    sn = rx * ps%nx(j) + rz * ps%nz(j)              ! along the wall normal, from the particle
    st = abs(rx * ps%nz(j) - rz * ps%nx(j))         ! across it
    gap = sn - ps%wall_depth(j)                      ! signed distance to the wall's face
    if (gap >= 0.0_dp .or. gap < -MAX_PUSH * s .or. st > TANGENT * s) gap = 0.0_dp
  end function crossing

  !> The signed distance of the point (x, z) in front of wall particle j's face.
  pure real(dp) function face_distance(j, x, z)
    integer, intent(in) :: j
    real(dp), intent(in) :: x, z
    face_distance = (x - ps%x(j)) * ps%nx(j) + (z - ps%z(j)) * ps%nz(j) - ps%wall_depth(j)
  end function face_distance

  !> The wall particles (with a face: wall_depth > 0) closer than sqrt(reach2) to fluid
  !> particle i, in the 3 x 3 cells around its cell at the last sort (they hold everything
  !> within 2h of it: the Verlet-skin argument of sph_neighbours), in scan order: their
  !> number m and, with list, the first cap of them.
  subroutine scan_walls(i, reach2, m, cap, list)
    integer, intent(in) :: i, cap
    real(dp), intent(in) :: reach2
    integer, intent(out) :: m
    integer, intent(inout), optional :: list(:)
    integer :: ix, iz, dx, dz, j1, j2, j
    real(dp) :: rx, rz
    call grid_cell_xz(i, ix, iz)
    m = 0
    do dz = -1, 1
      do dx = -1, 1
        call grid_cell_range(ix + dx, iz + dz, j1, j2)
        do j = j1, j2
          if (ps%kind(j) /= FIXED_BOUNDARY .and. ps%kind(j) /= MOVING_BOUNDARY) cycle
          if (.not. (ps%wall_depth(j) > 0.0_dp)) cycle
          rx = ps%x(i) - ps%x(j)
          rz = ps%z(i) - ps%z(j)
          if (rx * rx + rz * rz >= reach2) cycle
          m = m + 1
          if (present(list) .and. m <= cap) list(m) = j
        end do
      end do
    end do
  end subroutine scan_walls

  !> The near-wall lists of every fluid particle (count, then fill).
  subroutine build_near_lists(reach2)
    real(dp), intent(in) :: reach2
    integer :: i, m, total
    integer :: buf(MAX_LIST)
    if (allocated(near_start)) then
      if (size(near_start) /= ps%n + 1) deallocate(near_start)
    end if
    if (.not. allocated(near_start)) allocate(near_start(ps%n + 1))
    !$omp parallel do private(m) schedule(dynamic, 64)
    do i = 1, ps%n
      m = 0
      if (ps%kind(i) == FLUID) call scan_walls(i, reach2, m, 0)
      near_start(i + 1) = min(m, MAX_LIST)
    end do
    !$omp end parallel do
    near_start(1) = 0
    do i = 1, ps%n
      near_start(i + 1) = near_start(i) + near_start(i + 1)
    end do
    total = near_start(ps%n + 1)
    if (allocated(near_list)) then
      if (size(near_list) < total) deallocate(near_list)
    end if
    if (.not. allocated(near_list)) allocate(near_list(max(total + total / 8, 1024)))
    !$omp parallel do private(m, buf) schedule(dynamic, 64)
    do i = 1, ps%n
      if (ps%kind(i) /= FLUID) cycle
      call scan_walls(i, reach2, m, MAX_LIST, buf)
      m = near_start(i + 1) - near_start(i)
      near_list(near_start(i) + 1:near_start(i + 1)) = buf(1:m)
    end do
    !$omp end parallel do
    near_epoch = grid_epoch
  end subroutine build_near_lists

end module sph_wall_contact
