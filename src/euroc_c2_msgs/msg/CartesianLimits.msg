# Limits of the TCP motion; zero means "ignore".
Limits translational
Limits rotational
