! Body of particle_rates (kind wp = dp) and particle_rates_mixed (wp = sp, physics.precision
! = "mixed"), included by sph_forces.f90: the rates of one particle, written once for both.
! Partner data, kernel, pair terms and their sums are of kind wp; the repulsive-wall pairs,
! the extrapolated wall's pressure and the statistics stay double.  The generic calls
! own_record, gather_partners, gather_sps, own_sps and kernel_tables resolve by kind.
! meson does not see Fortran include files (mesonbuild/meson#11549): after editing this
! file, touch fortran/sph_forces.f90 (or rebuild from scratch) so that it is recompiled.
    integer, intent(in) :: i
    real(dp), intent(inout) :: amax2, cmax, sigma
    integer, intent(inout) :: worst
    ! the pair loop's buffers and sums in the kind wp; the repulsive-wall pairs, the wall
    ! pressure and the statistics in double
    real(wp) :: r2s(LB), fs(LB), ws(LB), vols(LB)
    real(wp) :: xs(LB), zs(LB), us(LB), wsv(LB), rhos(LB), ps_(LB)
    real(wp) :: ms(LB), css(LB), txs(LB), txzs(LB), tzs(LB)
    integer :: jw(LB), jdx(LB)
    real(dp) :: rxw(LB), rzw(LB), r2w(LB), fw(LB), wwall(LB)
    integer :: ns, nk, nw, nl0, ntot, k, j, ki
    real(wp) :: xi, zi, ui, wi, rhoi, pi_, ci, mi, h, eta2, four_h2, irhoi2
    real(wp) :: rx, rz, dvx, dvz, vr, mj, fk, pfac, mu, pij, lam, c_av, c_lam
    real(wp) :: ax, az, drho, sig, uxs, wxs, dudx, dudz, dwdx, dwdz, volj, rhobar
    real(wp) :: fxk, fzk, m11, det, pj2, c_diff
    real(wp) :: wtx, wtz, gt, gn, gp, rt
    real(wp) :: txi, txzi, tzi, rsum, dinv, d2, rj2, dall
    real(wp) :: sw, spw, srw, gax, gaz, wk, pi_irhoi2
    real(wp) :: hs0, hs1
    real(wp), parameter :: tiny_c2 = 1.0e-20_wp   ! padding partners have c = 0
    real(dp) :: rxd, rzd, r2d, fxw, fzw, a2, pw, pten, hd, eta2d
    logical :: fluid_i, repulsive, sps, corrected, wall_visc

    ki = ps%kind(i)
    if (ki == INACTIVE) then
      ps%ax(i) = 0.0_dp; ps%az(i) = 0.0_dp; ps%drho(i) = 0.0_dp
      ps%ux(i) = 0.0_dp; ps%wx(i) = 0.0_dp; ps%fx(i) = 0.0_dp; ps%fz(i) = 0.0_dp
      return
    end if
    fluid_i = (ki == FLUID)
    repulsive = (cfg%boundary == BC_REPULSIVE)
    sps = (cfg%viscosity == VISC_LAMINAR_SPS) .and. fluid_i
    h = real(cfg%h, wp)
    eta2 = 0.01_wp * h * h
    four_h2 = 4.0_wp * h * h
    hd = cfg%h
    eta2d = 0.01_dp * hd * hd
    ! particle i's own data in the kind wp (its position as the partners' records hold it)
    call own_record(i, xi, zi, ui, wi, rhoi, pi_, mi, ci)
    irhoi2 = 1.0_wp / (rhoi * rhoi)

    nl0 = nl_start(i)
    ntot = nl_start(i + 1) - nl0
    if (ntot >= MAX_LIST - 1) worst = max(worst, i)     ! the list was cut: clumping

    ! ---- gather the SPH partners' records into contiguous buffers, with their squared
    !      distances and zero mass for the partners beyond 2h (or coincident), so that they
    !      add nothing, and pad them to whole vectors with partners that add nothing either,
    !      so that the loops below have no scalar remainder (sph_gather.c): ns entries, nk
    !      of them within 2h
    call gather_partners(nl_nsph(i), nl(nl0 + 1:nl0 + nl_nsph(i)), i, xi, zi, four_h2, nk, ns, jdx, &
                         r2s, xs, zs, us, wsv, rhos, ps_, ms, css)
    if (nk > MAX_NEIGHBOURS) worst = max(worst, i)
    if (sps) call gather_sps(ns, jdx, txs, txzs, tzs)

    ! ---- wall partners within 2h (repulsive boundaries)
    nw = 0
    do k = nl_nsph(i) + 1, ntot
      j = nl(nl0 + k)
      rxd = ps%x(i) - ps%x(j)
      rzd = ps%z(i) - ps%z(j)
      r2d = rxd * rxd + rzd * rzd
      if (r2d >= 4.0_dp * hd * hd .or. r2d < 1.0e-18_dp) cycle
      nw = nw + 1
      jw(nw) = j; rxw(nw) = rxd; rzw(nw) = rzd; r2w(nw) = r2d
    end do

    ! ---- the kernel's F and W
    call kernel_tables(cfg%kernel, h, ns, r2s, fs, ws)

    ! Wall-tangential gradient correction next to repulsive walls.  Their single layer of
    ! particles leaves the fluid's kernel support truncated, so fluid beside a vertical
    ! wall feels only part of the hydrostatic pressure gradient along the wall and sinks.
    ! The pressure-gradient part of the momentum equation is renormalised along the wall
    ! tangent t of the nearest wall particle (a one-directional kernel gradient correction,
    ! Bonet & Lok 1999): grad W -> grad W + (1/M_tt - 1) (grad W . t) t,
    ! M_tt = sum_j V_j (x_j - x_i).t (grad_i W_ij . t).  The normal direction is left to the
    ! repulsive force.  With L = I + (1/M_tt - 1) t t^T the corrected pressure-gradient part
    ! is the plain one (in the sums below) plus (1/M_tt - 1) (g.t) t, g.t the tangential
    ! component of g = -sum_j m_j (p_j - p_i)/rho_j^2 grad W_ij, summed here.
    corrected = .false.
    if (cfg%gradient_correction .and. fluid_i .and. nw > 0) then
      k = minloc(r2w(1:nw), 1)
      wtx = real(ps%nz(jw(k)), wp)
      wtz = real(-ps%nx(jw(k)), wp)
      m11 = 0.0_wp
      gt = 0.0_wp
      gn = 0.0_wp
      gp = 0.0_wp
      !$omp simd private(volj, rt, dinv) reduction(+: m11, gt, gn, gp)
      do k = 1, ns
        dinv = 1.0_wp / rhos(k)
        volj = ms(k) * dinv
        rt = (xi - xs(k)) * wtx + (zi - zs(k)) * wtz
        m11 = m11 - volj * fs(k) * rt**2
        gt = gt + volj * fs(k) * rt
        gn = gn + volj * fs(k) * ((xi - xs(k)) * wtz - (zi - zs(k)) * wtx)
        gp = gp - volj * dinv * fs(k) * (ps_(k) - pi_) * rt
      end do
      ! only where the support is cut by the wall, not along it (free surface, corners):
      ! the kernel-gradient sum then points along the wall normal
      if (m11 > 0.3_wp .and. m11 < 1.0_wp .and. abs(gt) < 0.25_wp * abs(gn)) then
        det = 1.0_wp / m11 - 1.0_wp
        corrected = .true.
      end if
    end if

    ! ---- SPH sums: pressure, continuity and viscosity in one loop per viscosity (with
    !      artificial viscosity XSPH as well; the SPS terms and, for laminar viscosity,
    !      XSPH in loops of their own, which keep the loops' variables in registers).
    ! Momentum: p_i/rho_i^2 + p_j/rho_j^2 = (p_j - p_i)/rho_j^2 + p_i (1/rho_i^2 + 1/rho_j^2):
    ! next to a repulsive wall the gradient part gets the corrected kernel gradient (after
    ! these loops), the part that keeps particles evenly spaced (zero for a full, uniform
    ! neighbourhood) the plain one.  One division per pair gives 1/rho_j^2, 1/(r^2 + eta^2)
    ! and 1/(rho_i + rho_j) (= 1/(2 rhobar)).
    ! XSPH: v_hat_i - v_i = eps sum_j m_j (v_j - v_i) W_ij / rhobar.
    ax = 0.0_wp; az = 0.0_wp; drho = 0.0_wp; sig = 0.0_wp
    uxs = 0.0_wp; wxs = 0.0_wp
    select case (cfg%viscosity)
    case (VISC_ARTIFICIAL)
      ! Monaghan's artificial viscosity: Pi_ij = -alpha cbar mu_ij / rhobar for approaching
      ! pairs, mu = h v.r/(r^2 + eta^2)
      c_av = real(-cfg%alpha * h, wp)
      pi_irhoi2 = pi_ * irhoi2
      !$omp simd private(rx, rz, mj, fk, dvx, dvz, vr, pj2, pfac, mu, pij, rsum, dinv, &
      !$omp&             d2, rj2, dall, rhobar) reduction(+: ax, az, drho, uxs, wxs) reduction(max: sig)
      do k = 1, ns
        rx = xi - xs(k)
        rz = zi - zs(k)
        mj = ms(k)
        fk = fs(k)
        dvx = ui - us(k)
        dvz = wi - wsv(k)
        vr = dvx * rx + dvz * rz
        rsum = rhoi + rhos(k)
        d2 = r2s(k) + eta2
        rj2 = rhos(k) * rhos(k)
        dall = 1.0_wp / (rj2 * d2 * rsum)
        dinv = dall * rj2                       ! 1/((r^2 + eta^2)(rho_i + rho_j))
        rhobar = 2.0_wp * dinv * d2             ! 1/rhobar
        mu = vr * rsum * dinv
        sig = max(sig, merge(mu, 0.0_wp, mj > 0.0_wp))
        pj2 = dall * d2 * rsum                  ! 1/rho_j^2
        pfac = pi_irhoi2 + ps_(k) * pj2
        ! only approaching pairs (vr < 0) feel it: min(vr, 0) (a merge around a division
        ! would stop the loop from vectorising)
        pij = c_av * (ci + css(k)) * min(vr, 0.0_wp) * dinv
        ax = ax - mj * fk * (pfac + pij) * rx
        az = az - mj * fk * (pfac + pij) * rz
        drho = drho + mj * vr * fk
        uxs = uxs - mj * dvx * ws(k) * rhobar
        wxs = wxs - mj * dvz * ws(k) * rhobar
      end do
    case default
      ! the laminar viscosity of Lo & Shao (2002):
      ! sum_j 4 nu m_j (r.gradW) / ((rho_i + rho_j)(r^2 + eta^2)) v_ij; with SPS (fluid i)
      ! the SPS stress divergence sum_j m_j (tau_i/rho_i^2 + tau_j/rho_j^2) . grad W (the
      ! stored tau being tau/rho) and the velocity gradient for the next stress update.
      c_lam = real(4.0_wp * cfg%nu, wp)
      pi_irhoi2 = pi_ * irhoi2
      !$omp simd private(rx, rz, mj, fk, dvx, dvz, vr, pj2, pfac, lam, mu, rsum, dinv, &
      !$omp&             d2, rj2, dall) reduction(+: ax, az, drho) reduction(max: sig)
      do k = 1, ns
        rx = xi - xs(k)
        rz = zi - zs(k)
        mj = ms(k)
        fk = fs(k)
        dvx = ui - us(k)
        dvz = wi - wsv(k)
        vr = dvx * rx + dvz * rz
        rsum = rhoi + rhos(k)
        d2 = r2s(k) + eta2
        rj2 = rhos(k) * rhos(k)
        dall = 1.0_wp / (rj2 * d2 * rsum)
        dinv = dall * rj2
        mu = vr * rsum * dinv
        sig = max(sig, merge(mu, 0.0_wp, mj > 0.0_wp))
        pj2 = dall * d2 * rsum
        pfac = pi_irhoi2 + ps_(k) * pj2
        lam = c_lam * mj * r2s(k) * fk * dinv
        ax = ax - mj * fk * pfac * rx + lam * dvx
        az = az - mj * fk * pfac * rz + lam * dvz
        drho = drho + mj * vr * fk
        vols(k) = mj * rhos(k) * pj2             ! m_j / rho_j
      end do
      ! the SPS stress divergence and the velocity gradient in a loop of their own: with
      ! the sums above they would not fit in the 16 vector registers of AVX2
      if (sps) then
        dudx = 0.0_wp; dudz = 0.0_wp; dwdx = 0.0_wp; dwdz = 0.0_wp
        call own_sps(i, txi, txzi, tzi)
        !$omp simd private(dvx, dvz, fxk, fzk, volj) &
        !$omp&     reduction(+: ax, az, dudx, dudz, dwdx, dwdz)
        do k = 1, ns
          fxk = fs(k) * (xi - xs(k))
          fzk = fs(k) * (zi - zs(k))
          ax = ax + ms(k) * ((txi + txs(k)) * fxk + (txzi + txzs(k)) * fzk)
          az = az + ms(k) * ((txzi + txzs(k)) * fxk + (tzi + tzs(k)) * fzk)
          ! velocity gradient: sum_j V_j (v_j - v_i) (x) grad W, v_j - v_i = -dv
          dvx = ui - us(k)
          dvz = wi - wsv(k)
          volj = vols(k)
          dudx = dudx - volj * dvx * fxk
          dudz = dudz - volj * dvx * fzk
          dwdx = dwdx - volj * dvz * fxk
          dwdz = dwdz - volj * dvz * fzk
        end do
        ps%sxx(i) = dudx
        ps%szz(i) = dwdz
        ps%sxz(i) = 0.5_wp * (dudz + dwdx)
      end if
      ! XSPH in a loop of its own: in the loops above its two sums would push the SPS loop's
      ! variables out of the 16 vector registers
      if (cfg%eps_xsph > 0.0_wp .and. fluid_i) then
        !$omp simd reduction(+: uxs, wxs)
        do k = 1, ns
          uxs = uxs - ms(k) * (ui - us(k)) * ws(k) * 2.0_wp / (rhoi + rhos(k))
          wxs = wxs - ms(k) * (wi - wsv(k)) * ws(k) * 2.0_wp / (rhoi + rhos(k))
        end do
      end if
    end select
    ! next to a repulsive wall, the correction of the pressure-gradient part: (L - I) g =
    ! (1/M_tt - 1) (g.t) t (the sums above hold g with the plain kernel gradient)
    if (corrected) then
      ax = ax + det * gp * wtx
      az = az + det * gp * wtz
    end if
    if (cfg%eps_xsph > 0.0_wp .and. fluid_i) then
      uxs = real(cfg%eps_xsph * uxs, wp)
      wxs = real(cfg%eps_xsph * wxs, wp)
    else
      uxs = 0.0_wp
      wxs = 0.0_wp
    end if

    ! ---- extrapolated walls: the density the fluid around wall particle i implies, from
    !      the generalised wall condition of Adami, Hu & Adams (2012)
    !        p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f (x_w - x_f) W_wf] / sum_f W_wf
    !      (the fluid's pressure, Shepard-averaged, carried to the wall particle by the
    !      hydrostatic and, for a moving wall, inertial gradient).  The wall's continuity rate
    !      is kept, so that fluid driven at the wall meets the stiff response of a dynamic
    !      boundary, and the density is relaxed towards that of p_w over wall_relaxation
    !      seconds: drho_w/dt = sum_f m_f v_wf . grad W_wf + (rho(p_w) - rho_w) / tau.  A
    !      dynamic wall's density drifts up under waves (its level creeps, lifting the
    !      fluid); the relaxation holds it at the fluid's pressure.  With dbc_clamp (free
    !      surface flows) p_w >= 0 and p_w >= -p_f of every fluid particle in its support,
    !      so the pair term p_f/rho_f^2 + p_w/rho_w^2 never draws fluid in tension (next to a
    !      decelerating paddle, at the free surface) into the wall.
    if (.not. fluid_i .and. cfg%boundary == BC_EXTRAPOLATED) then
      sw = 0.0_wp; spw = 0.0_wp; srw = 0.0_wp; pten = 0.0_dp
      gax = real(-ps%ax(i), wp)                         ! (g - a_w), g = (0, -g)
      gaz = real(-cfg%g - ps%az(i), wp)
      do k = 1, ns
        wk = merge(ws(k), 0.0_wp, ms(k) > 0.0_wp)
        sw = sw + wk
        spw = spw + ps_(k) * wk
        srw = srw + rhos(k) * wk * (gax * (xi - xs(k)) + gaz * (zi - zs(k)))
        if (wk > 0.0_wp) pten = max(pten, real(-ps_(k), dp))
      end do
      pw = 0.0_dp
      if (sw > 0.0_wp) pw = (spw + srw) / sw
      if (cfg%dbc_clamp) then
        pw = max(pw, 0.0_dp, pten)
      else
        pw = max(pw, -0.5_dp * cfg%b)
      end if
      drho = drho + real((tait_density(pw, cfg%rho_ref, cfg%b, cfg%gamma) - rhoi) / cfg%wall_relaxation, wp)
    end if

    ! ---- density diffusion (delta-SPH, Molteni & Colagrossi 2009), fluid pairs only:
    !      D_i = 2 delta h c0 sum_j (rho_i - rho_j) F_ij r^2/(r^2 + eta^2) V_j,
    !      and the same with the hydrostatic part of rho_i - rho_j taken out (Fourtakas et al.
    !      2019).  That part is the integral of the hydrostatic gradient
    !      d rho/dz = -rho g / c^2 between the two particles, by the trapezoidal rule:
    !        rho_i^H - rho_j^H = g (z_j - z_i) (rho_i/c_i^2 + rho_j/c_j^2) / 2,
    !      which agrees with the paper's rho0 ((1 + rho0 g (z_j - z_i)/B)^(1/gamma) - 1) to
    !      first order in z_j - z_i, is exact to second order in a Tait hydrostatic column
    !      (the paper's form leaves a second-order rest that drains mass, since it is not odd
    !      in z_j - z_i), and keeps the term antisymmetric, so that it conserves mass.
    if (cfg%diffusion /= DIFFUSION_NONE .and. fluid_i) then
      c_diff = real(2.0_wp * cfg%delta * h * cfg%c0, wp)
      hs1 = 0.0_wp
      if (cfg%diffusion == DIFFUSION_FOURTAKAS) hs1 = real(0.5_dp * cfg%g, wp)
      hs0 = rhoi / (ci * ci)
      !$omp simd private(j) reduction(+: drho)
      do k = 1, ns
        j = jdx(k)
        drho = drho + c_diff * ((rhoi - rhos(k)) - hs1 * (zs(k) - zi) * (hs0 + rhos(k) / (css(k) * css(k) + tiny_c2))) &
                      * fs(k) * r2s(k) / (r2s(k) + eta2) &
                      * (ms(k) * merge(1.0_wp, 0.0_wp, ps%kind(j) == FLUID)) / rhos(k)
      end do
    end if

    ! ---- repulsive walls: force on fluid i from wall particles, or (for a wall particle i)
    !      the reaction of the fluid particles it repels
    if (nw > 0) then
      ! the wall viscosity (off by default: physics.wall_viscosity = 0) needs the kernel
      wall_visc = (cfg%wall_viscosity > 0.0_dp)
      if (wall_visc) call kernel_tables(cfg%kernel, hd, nw, r2w, fw, wwall)
      if (fluid_i) then
        do k = 1, nw
          j = jw(k)
          call repulsive_acceleration(rxw(k), rzw(k), ps%u(i), ps%w(i), ps%cs(i), ps%z(i), ps%u(j), ps%w(j), &
                                      ps%nx(j), ps%nz(j), ps%z(j), ps%spacing(j), fxw, fzw)
          ax = ax + real(fxw, wp)
          az = az + real(fzw, wp)
          if (wall_visc) then
            call wall_viscosity_acceleration(ps%mass(i) / ps%rho(i), r2w(k) * fw(k), r2w(k), eta2d, &
                                             ps%u(i) - ps%u(j), ps%w(i) - ps%w(j), fxw, fzw)
            ax = ax + real(fxw, wp)
            az = az + real(fzw, wp)
          end if
          sig = max(sig, real(((ps%u(i) - ps%u(j)) * rxw(k) + (ps%w(i) - ps%w(j)) * rzw(k)) / (r2w(k) + eta2d), wp))
        end do
      else
        ! i is a wall particle: reaction = - sum_j m_j f_(j <- i)
        do k = 1, nw
          j = jw(k)
          call repulsive_acceleration(-rxw(k), -rzw(k), ps%u(j), ps%w(j), ps%cs(j), ps%z(j), &
                                      ps%u(i), ps%w(i), ps%nx(i), ps%nz(i), ps%z(i), ps%spacing(i), fxw, fzw)
          ax = ax - real(ps%mass(j) * fxw, wp)
          az = az - real(ps%mass(j) * fzw, wp)
          if (wall_visc) then
            call wall_viscosity_acceleration(ps%mass(j) / ps%rho(j), r2w(k) * fw(k), r2w(k), eta2d, &
                                             ps%u(j) - ps%u(i), ps%w(j) - ps%w(i), fxw, fzw)
            ax = ax - real(ps%mass(j) * fxw, wp)
            az = az - real(ps%mass(j) * fzw, wp)
          end if
        end do
      end if
    end if

    sigma = max(sigma, real(sig, dp))
    if (fluid_i) then
      az = az - real(cfg%g, wp)
      ps%ax(i) = ax
      ps%az(i) = az
      ps%drho(i) = drho
      ps%ux(i) = ps%u(i) + uxs
      ps%wx(i) = ps%w(i) + wxs
      ps%fx(i) = 0.0_dp
      ps%fz(i) = 0.0_dp
      a2 = ax * ax + az * az
      amax2 = max(amax2, a2)
      cmax = max(cmax, ps%cs(i))
    else
      ! boundary particle: its motion is prescribed; keep the force the fluid exerts on it
      if (repulsive) then
        ps%fx(i) = ax
        ps%fz(i) = az
        ps%drho(i) = 0.0_dp
      else
        ps%fx(i) = ps%mass(i) * ax
        ps%fz(i) = ps%mass(i) * az
        ps%drho(i) = drho
      end if
      ! ax, az of a boundary particle hold its prescribed acceleration (move_groups)
      if (ki == FIXED_BOUNDARY) then
        ps%ax(i) = 0.0_dp
        ps%az(i) = 0.0_dp
      end if
      ps%ux(i) = ps%u(i)
      ps%wx(i) = ps%w(i)
    end if
