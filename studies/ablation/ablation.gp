# Ablation figure from the CSVs of studies/ablation/ (scripts/results/ablation.sh). Call:
#   gnuplot -e "dir='results/ablation'" studies/ablation/ablation.gp
if (!exists("dir")) dir = "results/ablation"
set datafile separator ","
set terminal pngcairo size 1400,1000 font "Sans,10" noenhanced
set grid
set key autotitle columnhead
done(c) = strcol("status") eq "completed" ? column(c) : NaN
at(g, c) = column("law.mrac.gamma") == g ? done(c) : NaN
from(w, c) = column("run.tail_start_s") == w ? done(c) : NaN
set output dir."/ablation.png"
set multiplot layout 2,2 title "Ablations at the paper's gamma2 = 200, tau = 10 ms (issue 13); MRAC at the matched gain Gamma = gamma2 / tau = 2e4"

set title "VI.A: tracking against Omega1 (dashed: MRAC at Gamma = 2e4)"
set xlabel "omega1 (Omega1 = omega1 I)"
set ylabel "max |e| over the run"
set key top left
plot dir."/omega1_square.csv" using (done("omega1")):(done("max_e")) with linespoints pt 7 lc rgb "#1f77b4" title "square weight", \
     dir."/omega1_chirp.csv" using (done("omega1")):(done("max_e")) with linespoints pt 7 lc rgb "#ff7f0e" title "chirp weight", \
     dir."/omega1_noise.csv" using (done("omega1")):(done("max_e")) with linespoints pt 7 lc rgb "#2ca02c" title "noise weight", \
     dir."/mrac_square.csv" using (0):(at(20000, "max_e")):(1):(0) with vectors nohead dt 2 lw 2 lc rgb "#1f77b4" notitle, \
     dir."/mrac_chirp.csv" using (0):(at(20000, "max_e")):(1):(0) with vectors nohead dt 2 lw 2 lc rgb "#ff7f0e" notitle, \
     dir."/mrac_noise.csv" using (0):(at(20000, "max_e")):(1):(0) with vectors nohead dt 2 lw 2 lc rgb "#2ca02c" notitle

set title "VI.A: weight estimation, RMS |W - W_hat| / RMS |W| over t >= 10 s"
set ylabel "relative RMS weight error"
set key top left
plot dir."/omega1_square.csv" using (done("omega1")):(done("rel_rms_w_tilde_tail")) with linespoints pt 7 lc rgb "#1f77b4" title "square weight (Fig. 5)", \
     dir."/omega1_chirp.csv" using (done("omega1")):(done("rel_rms_w_tilde_tail")) with linespoints pt 7 lc rgb "#ff7f0e" title "chirp weight (Fig. 8)", \
     dir."/omega1_noise.csv" using (done("omega1")):(done("rel_rms_w_tilde_tail")) with linespoints pt 7 lc rgb "#2ca02c" title "noise weight (Fig. 10)"

set title "VI.B, Remark 7: the slow part of the first transient, max |e| on [2.5, 5] s"
set xlabel "MRAC Gamma"
set ylabel "max |e| on [2.5, 5] s"
set logscale xy
set format y "%.0e"
set xrange [10:40000]
set key top right
plot dir."/remark7_mrac.csv" using (done("law.mrac.gamma")):(done("max_e_tail")) with linespoints pt 7 lw 2 lc rgb "black" title "MRAC", \
     for [i = 1:4] dir."/remark7_omega1.csv" every ::(i - 1)::(i - 1) using (10):(done("max_e_tail")):(39990):(0) \
         with vectors nohead dt 2 lw 2 lc rgb word("#2ca02c #1f77b4 #ff7f0e #d62728", i) title "DF-MRAC, omega1 = ".word("0 0.5 0.9 1", i)
unset xrange
set format y "%g"

set title "VI.B, Remark 6 (Omega1 = I, Theorem 2): W_hat -> W only under persistent excitation"
set xlabel "gamma2 (Gamma_eq = gamma2 / tau for DF-MRAC)"
set ylabel "RMS |W - W_hat| / |W| over t >= 70 s of 80 s"
set key bottom right
set yrange [0.001:2]
# every 3::2: the rows of the window t >= 70 s (the inner axis run.tail_start_s = 10, 40, 70)
plot dir."/remark6_sine.csv" every 3::2 using (done("law.dfmrac.gamma2")):(from(70, "rel_rms_w_tilde_tail")) with linespoints pt 7 lw 2 lc rgb "#1f77b4" title "DF-MRAC, r = sin t (exciting)", \
     dir."/remark6_sine_mrac.csv" every 3::2 using (done("law.mrac.gamma")*0.01):(from(70, "rel_rms_w_tilde_tail")) with linespoints pt 6 lw 2 dt 2 lc rgb "#1f77b4" title "MRAC at Gamma = gamma2 / tau, r = sin t", \
     dir."/remark6_constant.csv" every 3::2 using (done("law.dfmrac.gamma2")):(from(70, "rel_rms_w_tilde_tail")) with linespoints pt 7 lw 2 lc rgb "#d62728" title "DF-MRAC, r = 1 (not exciting)"
unset multiplot
