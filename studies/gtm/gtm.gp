# Figures 15-23 of Yucelen & Calise (2011) from results/gtm/<run>/trajectory.csv: p, q, r against
# the commands and the reference model, and the six surface deflections. Call:
#   gnuplot -e "dir='results/gtm'" studies/gtm/gtm.gp
if (!exists("dir")) dir = "results/gtm"
set datafile separator ","
set terminal pngcairo size 1000,1000 font "Sans,10" noenhanced
set grid
set key top right
set xrange [0:30]
set xlabel "t (s)"
r2d = 180/pi
runs = "nominal_nominal lw_nominal lw_dfmrac lw_alr lw_alr_printed_gains lw_mrac lw_rud10ms_nominal lw_rud10ms_dfmrac lw_rud10ms_alr vt_nominal vt_dfmrac vt_alr vt_alr_printed_gains vt_mrac vt_ail70ms_nominal vt_ail70ms_dfmrac vt_ail70ms_alr"
do for [run in runs] {
  f = dir."/".run."/trajectory.csv"
  set output dir."/".run.".png"
  set multiplot layout 4,1 title "GTM: ".run." (damage at t = 2 s)"
  set ylabel "p (deg/s)"
  plot f using "t":(column("r_1")*r2d) with lines dt 2 lc "black" title "command", \
       f using "t":(column("xm_4")*r2d) with lines lc rgb "#2ca02c" title "reference model", \
       f using "t":(column("x_4")*r2d) with lines lw 1.5 lc rgb "#1f77b4" title "p"
  set ylabel "q (deg/s)"
  plot f using "t":(column("r_2")*r2d) with lines dt 2 lc "black" title "command", \
       f using "t":(column("xm_5")*r2d) with lines lc rgb "#2ca02c" title "reference model", \
       f using "t":(column("x_5")*r2d) with lines lw 1.5 lc rgb "#1f77b4" title "q"
  set ylabel "r (deg/s)"
  plot f using "t":(column("r_3")*r2d) with lines dt 2 lc "black" title "command", \
       f using "t":(column("xm_6")*r2d) with lines lc rgb "#2ca02c" title "reference model", \
       f using "t":(column("x_6")*r2d) with lines lw 1.5 lc rgb "#1f77b4" title "r"
  set ylabel "deflection (deg)"
  plot for [i=1:6] f using "t":sprintf("act_%d", i) with lines lw 1 title word("elevator aileron rudder Lspoiler Rspoiler stabilizer", i)
  unset multiplot
  unset output
}
