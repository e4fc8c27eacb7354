import os
import more.preprocessing as P
P.AUTO_SWITCH = float(os.environ.get("SWITCH", P.AUTO_SWITCH))
P.AUTO_MEMORY = float(os.environ.get("MEMORY", P.AUTO_MEMORY))
