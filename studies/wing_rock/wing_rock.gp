# Wing-rock figure from results/wing_rock/ (scripts/results/wing_rock.sh). Call:
#   gnuplot -e "dir='results/wing_rock'" studies/wing_rock/wing_rock.gp
if (!exists("dir")) dir = "results/wing_rock"
set datafile separator ","
set terminal pngcairo size 1400,1000 font "Sans,10" noenhanced
set grid
set output dir."/wing_rock.png"
set multiplot layout 2,2 title "Wing rock (MathWorks form): DF-MRAC (gamma2 = 50, tau = 10 ms, Omega1 = 0.5) and MRAC, exact and RBF bases; h = 62.5 us, checked at h/2"

set title "Roll angle: command, reference model and plant"
set xlabel "t (s)"
set ylabel "roll angle (rad)"
set key top center horizontal maxcols 2
set yrange [-1:1.7]
tr(run) = dir."/bases/".run."/trajectory.csv"
plot tr("exact_dfmrac") using "t":"r_1" with lines lw 1 lc rgb "gray" title "command r", \
     tr("exact_dfmrac") using "t":"xm_1" with lines lw 3 lc rgb "black" title "reference model", \
     tr("nominal") using "t":"x_1" with lines lw 1.5 lc rgb "#d62728" title "nominal controller only", \
     tr("exact_mrac_g10") using "t":"x_1" with lines lw 1.5 lc rgb "#2ca02c" title "MRAC, Gamma = 10, exact basis", \
     tr("exact_dfmrac") using "t":"x_1" with lines lw 1.5 dt 2 lc rgb "#1f77b4" title "DF-MRAC, exact basis", \
     tr("rbf5x5_dfmrac") using "t":"x_1" with lines lw 1.5 dt 3 lc rgb "#9467bd" title "DF-MRAC, RBF 5x5 + 1"

unset yrange
# Basis size s from the run's name (exact: 6 functions; RBF k x k + 1). The batch's rows: nominal,
# then per basis (exact, RBF 3, 5, 7, 9) DF-MRAC, MRAC at Gamma = 10, MRAC matched: rows 1 + 3 i + j.
size(n) = strstrt(n, "exact") > 0 ? 6 : strstrt(n, "rbf3x3") > 0 ? 10 : strstrt(n, "rbf5x5") > 0 ? 26 : strstrt(n, "rbf7x7") > 0 ? 50 : strstrt(n, "rbf9x9") > 0 ? 82 : NaN
set title "What the adaptive term leaves: RMS |Delta - W_hat' sigma| over t >= 20 s"
set xlabel "basis size s (6: the exact basis; 10 to 82: Gaussian RBF grids + 1)"
set ylabel "RMS residual (aileron units)"
set logscale y
set key top left
plot dir."/bases/metrics.csv" every 3::1::13 using (size(strcol("name"))):"rms_residual_tail" with linespoints pt 7 lw 2 lc rgb "#1f77b4" title "DF-MRAC", \
     dir."/bases/metrics.csv" every 3::2::14 using (size(strcol("name"))):"rms_residual_tail" with linespoints pt 5 lw 2 lc rgb "#2ca02c" title "MRAC, Gamma = 10", \
     dir."/bases/metrics.csv" every 3::3::15 using (size(strcol("name"))):"rms_residual_tail" with linespoints pt 9 lw 2 lc rgb "#ff7f0e" title "MRAC, Gamma = gamma2 / tau = 5000"
unset logscale y

# The study's rows: gamma2 outer, tau inner (2.5, 5, 10, 20, 50, 100 ms): tau index j is every 6::j.
# A point not converged at h/2 would have status "not converged ..." and is left out.
done(c) = strcol("status") eq "completed" ? column(c) : NaN
set title "The tau / gamma2 tradeoff (exact basis): max |e| over t >= 20 s and Theorem 1's rigorous bound"
set xlabel "gamma2"
set ylabel "max |e|, tail"
set logscale xy
set key top right
plot dir."/tau_gamma2.csv" every 6::0 using "law.dfmrac.gamma2":(done("max_e_tail")) with linespoints pt 7 lc rgb "#1f77b4" title "tau = 2.5 ms", \
     dir."/tau_gamma2.csv" every 6::2 using "law.dfmrac.gamma2":(done("max_e_tail")) with linespoints pt 5 lc rgb "#2ca02c" title "tau = 10 ms", \
     dir."/tau_gamma2.csv" every 6::5 using "law.dfmrac.gamma2":(done("max_e_tail")) with linespoints pt 9 lc rgb "#d62728" title "tau = 100 ms", \
     dir."/tau_gamma2.csv" every 6::2 using "law.dfmrac.gamma2":(done("rigorous_e_bound")) with lines dt 2 lw 2 lc rgb "#2ca02c" title "rigorous bound, tau = 10 ms", \
     dir."/tau_gamma2.csv" every 6::5 using "law.dfmrac.gamma2":(done("rigorous_e_bound")) with lines dt 2 lw 2 lc rgb "#d62728" title "rigorous bound, tau = 100 ms"

set title "...and what it costs: max |u| (the first step's response to e(0)) and TV(u)"
set ylabel "max |u|, TV(u) / 10"
plot dir."/tau_gamma2.csv" every 6::2 using "law.dfmrac.gamma2":(done("max_u")) with linespoints pt 7 lc rgb "#1f77b4" title "max |u|, tau = 10 ms", \
     dir."/tau_gamma2.csv" every 6::2 using "law.dfmrac.gamma2":(done("tv_u") / 10) with linespoints pt 5 lc rgb "#ff7f0e" title "TV(u) / 10, tau = 10 ms"
unset multiplot
