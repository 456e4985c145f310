# Convergence and responses before/after tuning (scalar plants). gnuplot -e "dir='OUT'" tune_scalar.gp
if (!exists("dir")) dir = "."
set datafile separator ","
set terminal pngcairo size 1000,800 font "Sans,10" noenhanced
set grid
set output dir."/tuning.png"
set multiplot layout 2,1 title "Tuning: cost per evaluation and the responses at the start and best points"
best = 1e300
set logscale y
set xlabel "evaluation"
set ylabel "cost"
plot dir."/history.csv" using "evaluation":"cost" with points pt 7 ps 0.5 title "evaluated", \
     '' using "evaluation":(best = (column("feasible") == 1 && column("objective") < best ? column("objective") : best), \
                            best < 1e300 ? best : NaN) with lines lw 2 title "best feasible so far (from the first feasible point)"
unset logscale y
set xlabel "t (s)"
set ylabel "x, x_m"
plot dir."/start/trajectory_1.csv" using "t":"xm_1" with lines lc "black" dt 2 title "reference model", \
     dir."/start/trajectory_1.csv" using "t":"x_1" with lines lw 1.5 title "start", \
     dir."/best/trajectory_1.csv" using "t":"x_1" with lines lw 1.5 title "best"
unset multiplot
