# The Gamma_Omega2 scale sweep (studies/gtm/gamma_sweep.toml) from its metrics.csv: the roll-rate
# error and the control activity against the scale s, per damage case and law. Diverged runs are
# left out (their errors are those of a run that stopped). Call:
#   gnuplot -e "dir='results/gtm/gamma_sweep'" studies/gtm/gamma_sweep.gp
if (!exists("dir")) dir = "results/gtm/gamma_sweep"
set datafile separator ","
set terminal pngcairo size 1200,500 font "Sans,10" noenhanced
set grid
set logscale xy
set key autotitle columnhead
f = dir."/metrics.csv"
scale(c) = real(substr(strcol("caption"), 5, strlen(strcol("caption"))))
row(prefix, c) = (strstrt(strcol("name"), prefix) == 1 && strcol("status") eq "completed") ? column(c) : NaN
set output dir."/gamma_sweep.png"
set multiplot layout 1,2 title "GTM T2: Gamma_Omega2 = s x the printed gains (ALR with kappa_m = 2.5 / s); (180/pi)^2 = 3283 dotted"
set xlabel "scale s"
set ylabel "max |e_p| (rad/s)"
set xrange [0.8:12500]
set arrow 1 from 3282.8, graph 0 to 3282.8, graph 1 nohead dt 3 lc rgb "gray40"
set key top right
plot f using (scale(0)):(row("lw_dfmrac_", "max_abs_e_4")) with linespoints pt 7 lc rgb "#1f77b4" title "left wingtip, DF-MRAC", \
     f using (scale(0)):(row("lw_alr_", "max_abs_e_4")) with linespoints pt 6 dt 2 lc rgb "#1f77b4" title "left wingtip, DF-MRAC + ALR", \
     f using (scale(0)):(row("vt_dfmrac_", "max_abs_e_4")) with linespoints pt 7 lc rgb "#d62728" title "vertical tail, DF-MRAC", \
     f using (scale(0)):(row("vt_alr_", "max_abs_e_4")) with linespoints pt 6 dt 2 lc rgb "#d62728" title "vertical tail, DF-MRAC + ALR", \
     0.1 with lines dt 2 lw 2 lc rgb "black" title "recovery threshold 0.1 rad/s"
set ylabel "TV(u) over the six commands (deg)"
set key top left
plot f using (scale(0)):(row("lw_dfmrac_", "tv_u")) with linespoints pt 7 lc rgb "#1f77b4" title "left wingtip, DF-MRAC", \
     f using (scale(0)):(row("lw_alr_", "tv_u")) with linespoints pt 6 dt 2 lc rgb "#1f77b4" title "left wingtip, DF-MRAC + ALR", \
     f using (scale(0)):(row("vt_dfmrac_", "tv_u")) with linespoints pt 7 lc rgb "#d62728" title "vertical tail, DF-MRAC", \
     f using (scale(0)):(row("vt_alr_", "tv_u")) with linespoints pt 6 dt 2 lc rgb "#d62728" title "vertical tail, DF-MRAC + ALR"
unset multiplot
