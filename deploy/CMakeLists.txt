# Built in a later stage (see ../ARCHITECTURE in shared/ and the open issues).
