# A trace file saved with the wrong extension.
t,BM,alpha
0,0,0
